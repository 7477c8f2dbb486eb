"""Zenoh transport benchmark: aiorobo over Zenoh against raw zenoh-python, two processes.

Throughput: a raw zenoh-python sender puts N samples in rmw_zenoh's format (BLOCK congestion
control, so nothing is dropped) to a receiver process that is one of
  raw       a zenoh-python callback that only counts,
  rosbags   a hand-written zenoh-python callback decoding the CDR with rosbags,
  aiorobo   an aiorobo Subscription over the Zenoh transport (async for ... count).
Each receiver counts from its first sample to its last; aiorobo's counts only what ``async for``
yields on its loop. Its subscription is RELIABLE KEEP_ALL(1000): like the baselines, which work on
Zenoh's own thread, it pushes back on the sender rather than losing samples. ``--keep-last``
uses KEEP_LAST(1000) instead: the sender then goes at its own pace and what the reader loses is
reported, not counted.
Latency: ping-pong medians (>= 1000 round trips), interleaved: raw zenoh (callbacks on Zenoh's
threads), the asyncio floor (the same over asyncio, the way one hands samples to a loop without
aiorobo: callback -> call_soon_threadsafe -> asyncio.Queue), and aiorobo at both ends, by
default and with ``Context(..., busy_poll=0.002)`` (the loop polls for the next sample for 2 ms
after one arrived instead of sleeping until a thread wakes it: a busy core meanwhile).
Every session: peer mode, tcp/127.0.0.1 only, multicast scouting off, shared memory OFF.

Both ends: ``zenoh_both_ends.py`` puts aiorobo at both ends of the topic (an aiorobo publisher
to an aiorobo subscription, through a loopback router), against zenoh-python pairs; its figures
are printed after the receive-side ones (``--both-ends``: only those).

Run: python tests/benchmarks/bench_zenoh.py [--quick] [--keep-last] [--both-ends | --shm]
(``--help``: this text)
"""

from __future__ import annotations

import json
import socket
import statistics
import subprocess
import sys
import threading
import time
from typing import Any

SMALL_N, LARGE_N, RTT_N, RUNS = 100_000, 1_000, 1_000, 3


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _config(listen: list[str], connect: list[str]):  # type: ignore[no-untyped-def]
    from aiorobo.transport.zenoh._config import session_config

    return session_config(connect=connect, listen=listen, extra={"scouting/delay": 0})


def _payload(size: str) -> tuple[str, bytes, str]:
    """(key, CDR bytes, type name) of the message used for ``size``."""
    from aiorobo import serialize
    from aiorobo.transport.zenoh._keys import data_key, dds_type_name

    if size == "small":
        from interfaces.std_msgs.msg import String as T

        msg = T(data="x" * 52)  # 64 bytes of CDR
    else:
        from interfaces.std_msgs.msg import UInt8MultiArray as T  # type: ignore[assignment]

        msg = T(data=bytes(1_000_000))  # type: ignore[arg-type, call-arg]
    name = T.__ros_type__
    return data_key(0, "/bench", dds_type_name(name), T.__ros_hash__), serialize(msg), name


# -- child processes ---------------------------------------------------------------------------


def receiver(kind: str, size: str, port: int, count: int) -> None:
    import zenoh

    key, _, type_name = _payload(size)
    listen = [f"tcp/127.0.0.1:{port}"]
    done = threading.Event()
    stamps: list[float] = []
    received, dropped = [count], [0]
    if kind == "aiorobo":
        import anyio

        from aiorobo import Context, History, Node, QoS, get_interface

        async def run() -> None:
            qos = QoS(
                depth=1000,
                history=History.KEEP_LAST if "--keep-last" in sys.argv else History.KEEP_ALL,
            )
            opts = {"connect": [], "listen": listen, "config": {"scouting/delay": 0}}
            async with Context("zenoh", **opts) as ctx, Node("sink", context=ctx) as node:  # type: ignore[arg-type]
                sub = node.create_subscription(get_interface(type_name), "bench", qos=qos)
                print("ready", flush=True)
                n, last = 0, [time.perf_counter()]

                async def watchdog(scope: anyio.CancelScope) -> None:
                    # samples lost under KEEP_LAST never arrive: stop after 2 s without any
                    while time.perf_counter() - last[0] < (60 if n == 0 else 2):
                        await anyio.sleep(0.25)
                    scope.cancel()

                async with anyio.create_task_group() as tg:
                    tg.start_soon(watchdog, tg.cancel_scope)
                    async for _ in sub:
                        n += 1
                        last[0] = time.perf_counter()
                        if n == 1:
                            stamps.append(last[0])
                        if n == count:
                            break
                    tg.cancel_scope.cancel()
                stamps.append(last[0])
                received[0] = n
                dropped[0] = sub.statistics().dropped

        anyio.run(run)
    else:
        session = zenoh.open(_config(listen, []))
        decode: object = None
        if kind == "rosbags":
            from rosbags.typesys import Stores, get_typestore

            store = get_typestore(Stores.ROS2_JAZZY)
            decode = lambda data: store.deserialize_cdr(data, type_name)  # noqa: E731
        n = [0]

        def on_sample(sample: zenoh.Sample) -> None:
            if decode is not None:
                decode(sample.payload.to_bytes())  # type: ignore[operator]
            n[0] += 1
            if n[0] == 1:
                stamps.append(time.perf_counter())
            if n[0] == count:
                stamps.append(time.perf_counter())
                done.set()

        _sub = session.declare_subscriber(key, zenoh.handlers.Callback(on_sample, indirect=False))
        print("ready", flush=True)
        if not done.wait(120):
            received[0] = n[0]
    seconds = stamps[-1] - stamps[0] if len(stamps) == 2 else float("inf")
    print(json.dumps({"seconds": seconds, "count": received[0], "dropped": dropped[0]}), flush=True)


def sender(size: str, port: int, count: int) -> None:
    import zenoh

    from aiorobo.transport.zenoh._attachment import pack_attachment

    key, payload, _ = _payload(size)
    session = zenoh.open(_config([f"tcp/127.0.0.1:{_port()}"], [f"tcp/127.0.0.1:{port}"]))
    pub = session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)
    time.sleep(0.5)
    gid = bytes(16)
    for seq in range(1, count + 1):
        pub.put(payload, attachment=pack_attachment(seq, time.time_ns(), gid))
    time.sleep(1.0)


def echo(kind: str, port: int) -> None:
    """Re-publish every ping as a pong."""
    if kind == "raw":
        import zenoh

        session = zenoh.open(_config([f"tcp/127.0.0.1:{port}"], []))
        pong = session.declare_publisher("pong")
        _sub = session.declare_subscriber(
            "ping",
            zenoh.handlers.Callback(  # type: ignore[arg-type]
                lambda s: pong.put(s.payload, attachment=s.attachment), indirect=False
            ),
        )
        print("ready", flush=True)
        time.sleep(120)
        return
    if kind == "asyncio":
        asyncio_echo(port)
        return
    poll = {"busy_poll": 0.002} if kind == "aiorobo-poll" else {}
    import anyio

    from aiorobo import Context, Node
    from interfaces.std_msgs.msg import String

    async def run() -> None:
        opts = {"connect": [], "listen": [f"tcp/127.0.0.1:{port}"], "config": {"scouting/delay": 0}}
        async with Context("zenoh", **opts, **poll) as ctx, Node("echo", context=ctx) as node:  # type: ignore[arg-type]
            pub = node.create_publisher(String, "pong", qos=10)
            sub = node.create_subscription(String, "ping", qos=10)
            print("ready", flush=True)
            with anyio.move_on_after(120):
                async for msg in sub:
                    await pub.publish(msg)

    anyio.run(run)


# -- the asyncio floor: the least any asyncio program pays (no aiorobo) ---------------------------


def _asyncio_inbox(session: Any, key: str) -> Any:
    """An asyncio.Queue filled from a zenoh callback via call_soon_threadsafe (the usual way)."""
    import asyncio

    import zenoh

    loop = asyncio.get_running_loop()
    queue: asyncio.Queue[tuple[bytes, bytes]] = asyncio.Queue()

    def on_sample(sample: zenoh.Sample) -> None:
        attachment = sample.attachment
        item = (sample.payload.to_bytes(), attachment.to_bytes() if attachment else b"")
        loop.call_soon_threadsafe(queue.put_nowait, item)

    return queue, session.declare_subscriber(
        key, zenoh.handlers.Callback(on_sample, indirect=False)
    )


def asyncio_echo(port: int) -> None:
    import asyncio

    import zenoh

    async def run() -> None:
        session = zenoh.open(_config([f"tcp/127.0.0.1:{port}"], []))
        pong = session.declare_publisher("pong")
        queue, _sub = _asyncio_inbox(session, "ping")
        print("ready", flush=True)
        while True:
            payload, attachment = await queue.get()
            pong.put(payload, attachment=attachment)

    asyncio.run(run())


def asyncio_ping(port: int, rounds: int) -> float:
    import asyncio

    import zenoh

    async def run() -> float:
        session = zenoh.open(_config([f"tcp/127.0.0.1:{_port()}"], [f"tcp/127.0.0.1:{port}"]))
        queue, _sub = _asyncio_inbox(session, "pong")
        pub = session.declare_publisher("ping")
        await asyncio.sleep(0.5)
        rtts = []
        for _ in range(rounds + 50):
            t = time.perf_counter()
            pub.put(b"x" * 64, attachment=bytes(33))
            await asyncio.wait_for(queue.get(), 2)
            rtts.append(time.perf_counter() - t)
        session.close()
        return statistics.median(rtts[50:]) * 1e6

    return asyncio.run(run())


# -- the driver --------------------------------------------------------------------------------


def _child(*args: str) -> subprocess.Popen[str]:
    proc = subprocess.Popen([sys.executable, __file__, *args], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    assert proc.stdout.readline().startswith("ready")
    return proc


def throughput(kind: str, size: str, count: int) -> tuple[float, int]:
    """(messages received per second, messages lost) for one receiver process of ``kind``."""
    port = _port()
    rx = _child(
        "receiver", kind, size, str(port), str(count), *(a for a in sys.argv if a == "--keep-last")
    )
    tx = subprocess.Popen([sys.executable, __file__, "sender", size, str(port), str(count)])
    try:
        assert rx.stdout is not None
        result = json.loads(rx.stdout.readline())
        return result["count"] / result["seconds"], count - result["count"]
    finally:
        for proc in (tx, rx):
            proc.kill()
            proc.wait()


def _spread(values: list[float]) -> str:
    """``median (min-max)`` of a few runs."""
    return f"{statistics.median(values):.0f} ({min(values):.0f}-{max(values):.0f})"


def ping(kind: str, rounds: int) -> float:
    """Median round trip in µs against an echo process of ``kind``."""
    import anyio
    import zenoh

    port = _port()
    child = _child("echo", kind, str(port))
    try:
        if kind == "raw":
            session = zenoh.open(_config([f"tcp/127.0.0.1:{_port()}"], [f"tcp/127.0.0.1:{port}"]))
            got = threading.Event()
            _sub = session.declare_subscriber(
                "pong",
                zenoh.handlers.Callback(lambda s: got.set(), indirect=False),  # type: ignore[arg-type]
            )
            pub = session.declare_publisher("ping")
            time.sleep(0.5)
            rtts = []
            for _ in range(rounds + 50):
                got.clear()
                t = time.perf_counter()
                pub.put(b"x" * 64, attachment=bytes(33))
                got.wait(2)
                rtts.append(time.perf_counter() - t)
            session.close()
            return statistics.median(rtts[50:]) * 1e6
        if kind == "asyncio":
            return asyncio_ping(port, rounds)

        from aiorobo import Context, Node
        from interfaces.std_msgs.msg import String

        async def run() -> float:
            opts: dict[str, Any] = {
                "connect": [f"tcp/127.0.0.1:{port}"],
                "listen": [f"tcp/127.0.0.1:{_port()}"],
            }
            if kind == "aiorobo-poll":
                opts["busy_poll"] = 0.002
            async with Context("zenoh", **opts) as ctx, Node("pinger", context=ctx) as node:
                pub = node.create_publisher(String, "ping", qos=10)
                sub = node.create_subscription(String, "pong", qos=10)
                await sub.wait_for_publishers(1, timeout=5)
                await pub.wait_for_subscribers(1, timeout=5)
                msg = String(data="x" * 52)
                rtts = []
                for _ in range(rounds + 50):
                    t = time.perf_counter()
                    await pub.publish(msg)
                    with anyio.fail_after(2):
                        await sub.receive()
                    rtts.append(time.perf_counter() - t)
                return statistics.median(rtts[50:]) * 1e6

        return anyio.run(run)
    finally:
        child.kill()
        child.wait()


def main() -> None:
    if "--help" in sys.argv or "-h" in sys.argv:
        print(__doc__)
        return
    quick = "--quick" in sys.argv
    small_n, large_n = (SMALL_N // 5, LARGE_N // 5) if quick else (SMALL_N, LARGE_N)
    runs = 1 if quick else RUNS
    from tests.benchmarks import zenoh_both_ends

    if "--both-ends" in sys.argv:
        zenoh_both_ends.run(runs, small_n, large_n)
        return
    if "--shm" in sys.argv:
        zenoh_both_ends.shared_memory(runs)
        return
    print(
        "Zenoh benchmark, RECEIVE SIDE ONLY (a raw zenoh-python sender): two processes, "
        f"tcp/127.0.0.1, multicast off, shared memory OFF, median (min-max) of {runs} "
        "interleaved runs"
    )
    kinds = ("raw", "rosbags", "aiorobo")
    for size, count in (("small", small_n), ("large", large_n)):
        rates: dict[str, list[float]] = {k: [] for k in kinds}
        lost = 0
        for _ in range(runs):
            for kind in kinds:
                rate, missing = throughput(kind, size, count)
                rates[kind].append(rate)
                lost += missing if kind == "aiorobo" else 0
        med = {k: statistics.median(v) for k, v in rates.items()}
        label = "64 B" if size == "small" else "1 MB"
        print(
            f"{label:>5} msgs/s: raw {_spread(rates['raw'])}  rosbags {_spread(rates['rosbags'])}"
            f"  aiorobo {_spread(rates['aiorobo'])} ({lost} of {runs * count} lost)"
        )
        print(
            f"       -> aiorobo {med['aiorobo'] / med['rosbags']:.2f}x hand-written, "
            f"{med['aiorobo'] / med['raw']:.2f}x raw counting"
        )
    rtts: dict[str, list[float]] = {"raw": [], "asyncio": [], "aiorobo": [], "aiorobo-poll": []}
    for _ in range(max(runs, 2)):  # interleaved runs
        for kind, values in rtts.items():
            values.append(ping(kind, RTT_N))
    med = {k: statistics.median(v) for k, v in rtts.items()}
    print(
        f"64 B RTT median (µs): raw {_spread(rtts['raw'])}, asyncio floor "
        f"{_spread(rtts['asyncio'])}, aiorobo {_spread(rtts['aiorobo'])}, aiorobo with "
        f"busy_poll=0.002 {_spread(rtts['aiorobo-poll'])}"
    )
    print(
        f"       -> aiorobo {med['aiorobo'] / med['raw']:.2f}x raw "
        f"({med['aiorobo'] / med['asyncio']:.2f}x the asyncio floor, which is "
        f"{med['asyncio'] / med['raw']:.2f}x raw); with busy_poll "
        f"{med['aiorobo-poll'] / med['raw']:.2f}x raw"
    )
    zenoh_both_ends.run(runs, small_n, large_n)
    zenoh_both_ends.shared_memory(runs)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "receiver":
        receiver(sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5]))
    elif len(sys.argv) > 1 and sys.argv[1] == "sender":
        sender(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
    elif len(sys.argv) > 1 and sys.argv[1] == "echo":
        echo(sys.argv[2], int(sys.argv[3]))
    else:
        main()
