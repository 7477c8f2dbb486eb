"""DDS transport benchmark: aiorobo at both ends against a hand-written cyclonedds-python pair
using the binding's own IDL classes, two processes on loopback.

Throughput (64 B std_msgs/String, 1 MB sensor_msgs/Image): a sender publishes N messages as
fast as it can, RELIABLE KEEP_ALL, to a receiver in another process that counts from its first
message to its last (aiorobo: ``async for`` on a KEEP_ALL(1000) subscription; the baseline: a
WaitSet loop taking and deserializing with the binding). Round trip: ping-pong medians over
RTT_N exchanges (aiorobo at both ends; the baseline with WaitSets; the asyncio floor, the
cheapest asyncio program on the binding, described at ``_floor_entities``). Every participant is
unicast on 127.0.0.1 with multicast off, inside a private network namespace where the machine
allows it (root).

Targets (issue #20): throughput >= 1.0x at 64 B and >= 0.8x at 1 MB; round trip <= 1.3x.

Run: python tests/benchmarks/bench_dds.py [--quick] [--only throughput|rtt] [--runs N]
(about 3.5 minutes in all, the round trip alone about 1.5; the medians of RUNS throughput and
RTT_RUNS round-trip runs, each kind's runs taking turns with the others').
"""

from __future__ import annotations

import ctypes
import json
import os
import statistics
import subprocess
import sys
import threading
import time
from typing import Any

SMALL_N, LARGE_N, RTT_N, RUNS, RTT_RUNS = 50_000, 500, 2_000, 3, 5
DOMAIN = 17
SMALL_TEXT = "x" * 56  # 4 (encapsulation) + 4 (length) + 57 (text, NUL) ~ 64 B of CDR


def _config() -> str:
    from aiorobo.transport.dds import loopback_config

    return loopback_config()


def _isolate() -> str:
    """A private network namespace with only lo up, where the machine allows it."""
    from tests.dds.dds_helpers import isolate_network

    return isolate_network()


# -- the baseline: the binding's own classes ----------------------------------------------------


def _binding_types() -> tuple[Any, Any]:
    from cyclonedds.idl import make_idl_struct
    from cyclonedds.idl import types as t

    time_ = make_idl_struct("Time_", "builtin_interfaces::msg::dds_::Time_",
                            {"sec": t.int32, "nanosec": t.uint32})  # fmt: skip
    header = make_idl_struct("Header_", "std_msgs::msg::dds_::Header_",
                             {"stamp": time_, "frame_id": str})  # fmt: skip
    string = make_idl_struct("String_", "std_msgs::msg::dds_::String_", {"data": str})
    image = make_idl_struct(
        "Image_",
        "sensor_msgs::msg::dds_::Image_",
        {"header": header, "height": t.uint32, "width": t.uint32, "encoding": str,
         "is_bigendian": t.byte, "step": t.uint32, "data": t.sequence[t.byte]},  # type: ignore[misc]
    )  # fmt: skip
    _classes["Time_"], _classes["Header_"] = time_, header
    return string, image


_classes: dict[str, Any] = {}


def _binding_entities(
    topic_name: list[tuple[str, str]], size: str, reader: bool, writer: bool
) -> dict[str, Any]:
    from cyclonedds.core import (
        InstanceState,
        Policy,
        Qos,
        ReadCondition,
        SampleState,
        ViewState,
        WaitSet,
    )
    from cyclonedds.domain import Domain, DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    string, image = _binding_types()
    cls = string if size == "64B" else image
    out: dict[str, Any] = {"domain": Domain(DOMAIN, _config())}
    dp = out["dp"] = DomainParticipant(DOMAIN)
    qos = Qos(Policy.Reliability.Reliable(10**9), Policy.History.KeepAll,
              Policy.ResourceLimits(1000, -1, -1))  # fmt: skip
    out["cls"] = cls
    for name, role in topic_name:
        topic = Topic(dp, name, cls)
        if role == "r":
            rd = out["reader"] = DataReader(dp, topic, qos)
            ws = out["waitset"] = WaitSet(dp)
            ws.attach(ReadCondition(rd, SampleState.Any | ViewState.Any | InstanceState.Any))
        else:
            out["writer"] = DataWriter(dp, topic, qos)
    return out


def _sample(cls: Any, size: str, n: int = 0) -> Any:
    if size == "64B":
        return cls(data=SMALL_TEXT)
    header = _classes["Header_"](stamp=_classes["Time_"](sec=n, nanosec=0), frame_id="bench")
    return cls(header=header, height=1,
               width=1_000_000, encoding="mono8", is_bigendian=0, step=1_000_000,
               data=bytes(1_000_000))  # fmt: skip


def binding_recv(size: str, n: int) -> None:
    from cyclonedds.util import duration

    e = _binding_entities([("rt/bench", "r")], size, reader=True, writer=False)
    print("READY", flush=True)
    got, first = 0, 0.0
    while got < n:
        e["waitset"].wait(duration(seconds=5))
        samples = e["reader"].take(256)
        if samples and not first:
            first = time.perf_counter()
        got += len(samples)
    print(json.dumps({"rate": (n - 1) / (time.perf_counter() - first)}), flush=True)


def binding_send(size: str, n: int) -> None:
    e = _binding_entities([("rt/bench", "w")], size, reader=False, writer=True)
    while not e["writer"].get_matched_subscriptions():
        time.sleep(0.01)
    time.sleep(0.3)
    msg = _sample(e["cls"], size)
    write = e["writer"].write
    for _ in range(n):
        write(msg)
    time.sleep(1.0)


def binding_echo(size: str, n: int) -> None:
    from cyclonedds.util import duration

    e = _binding_entities([("rt/ping", "r"), ("rt/pong", "w")], size, reader=True, writer=True)
    print("READY", flush=True)
    done = 0
    while done < n:
        e["waitset"].wait(duration(seconds=5))
        for s in e["reader"].take(16):
            e["writer"].write(s)
            done += 1


def binding_ping(size: str, n: int) -> None:
    from cyclonedds.util import duration

    e = _binding_entities([("rt/pong", "r"), ("rt/ping", "w")], size, reader=True, writer=True)
    while not e["writer"].get_matched_subscriptions() or not e["reader"].get_matched_publications():
        time.sleep(0.01)
    time.sleep(0.3)
    msg = _sample(e["cls"], size)
    rtts = []
    for _ in range(n):
        t0 = time.perf_counter()
        e["writer"].write(msg)
        while not e["reader"].take(1):
            e["waitset"].wait(duration(seconds=5))
        rtts.append(time.perf_counter() - t0)
    print(json.dumps({"rtt": statistics.median(rtts)}), flush=True)


# -- the asyncio floor: the binding's listener and raw bytes, no aiorobo ------------------------


def _floor_entities(names: list[tuple[str, str]]) -> tuple[dict[str, Any], Any]:
    """Binding entities taking and writing raw CDR bytes; the reader's listener wakes the
    asyncio loop, and a task that awaits a bare future takes and writes.

    The cheapest program measured here that does what an aiorobo node does on this stack:
    the listener keeps its Cyclone thread's Python thread state and only writes an eventfd
    that the loop watches (one syscall at each end; ``call_soon_threadsafe`` costs more), the
    loop's reader callback completes the future, and the task takes and writes raw bytes (no
    decoding, no encoding). It is the same shape as aiorobo's path, with nothing else in it.
    """
    import asyncio

    from cyclonedds.core import Listener

    e = _binding_entities(names, "64B", reader=True, writer=True)
    loop = asyncio.get_running_loop()
    fd = os.eventfd(0, os.EFD_NONBLOCK | os.EFD_CLOEXEC)
    waiting: list[asyncio.Future[None]] = []
    kept = threading.local()
    poke = os.eventfd_write

    def on_data(_reader: Any) -> None:
        if not getattr(kept, "kept", False):
            kept.kept = True
            ctypes.pythonapi.PyGILState_Ensure()  # keep this Cyclone thread's thread state
        poke(fd, 1)

    def woken() -> None:
        try:  # noqa: SIM105 (a context manager would cost the floor three calls)
            os.eventfd_read(fd)
        except BlockingIOError:
            pass
        if waiting:
            future = waiting.pop()
            if not future.done():
                future.set_result(None)

    def arrived() -> asyncio.Future[None]:
        future = loop.create_future()
        waiting.append(future)
        return future

    loop.add_reader(fd, woken)
    e["reader"].set_listener(Listener(on_data_available=on_data))
    return e, arrived


async def _floor_echo(size: str, n: int) -> None:
    from cyclonedds._clayer import ddspy_take, ddspy_write_ts
    from cyclonedds.core import InstanceState, SampleState, ViewState

    mask = SampleState.Any | ViewState.Any | InstanceState.Any
    e, arrived = _floor_entities([("rt/ping", "r"), ("rt/pong", "w")])
    print("READY", flush=True)
    reader, writer = e["reader"]._ref, e["writer"]._ref
    done = 0
    while done < n:
        taken = ddspy_take(reader, mask, 16)
        if not taken:
            await arrived()
            continue
        for data, info in taken:
            ddspy_write_ts(writer, data, info.source_timestamp)
            done += 1


async def _floor_ping(size: str, n: int) -> None:
    import asyncio

    from cyclonedds._clayer import ddspy_take, ddspy_write_ts
    from cyclonedds.core import InstanceState, SampleState, ViewState

    mask = SampleState.Any | ViewState.Any | InstanceState.Any
    e, arrived = _floor_entities([("rt/pong", "r"), ("rt/ping", "w")])
    while not e["writer"].get_matched_subscriptions() or not e["reader"].get_matched_publications():
        await asyncio.sleep(0.01)
    await asyncio.sleep(0.3)
    from aiorobo import serialize
    from interfaces.std_msgs.msg import String

    data = serialize(String(data=SMALL_TEXT))
    reader, writer = e["reader"]._ref, e["writer"]._ref
    rtts = []
    for _ in range(n):
        t0 = time.perf_counter()
        ddspy_write_ts(writer, data, time.time_ns())
        while not ddspy_take(reader, mask, 1):
            await arrived()
        rtts.append(time.perf_counter() - t0)
    print(json.dumps({"rtt": statistics.median(rtts)}), flush=True)


# -- aiorobo at both ends -----------------------------------------------------------------------


def _message(size: str) -> Any:
    from interfaces.sensor_msgs.msg import Image
    from interfaces.std_msgs.msg import Header, String

    if size == "64B":
        return String, String(data=SMALL_TEXT)
    return Image, Image(height=1, width=1_000_000, encoding="mono8", step=1_000_000,
                        data=bytes(1_000_000), header=Header(frame_id="bench"))  # fmt: skip


def _qos() -> Any:
    from aiorobo import History, QoS

    return QoS(depth=1000, history=History.KEEP_ALL)


def _context() -> Any:
    from aiorobo import Context

    return Context("dds", config=_config(), domain_id=DOMAIN, discovery_range="SYSTEM_DEFAULT",
                   busy_poll=float(os.environ.get("BENCH_DDS_BUSY_POLL", "0")))  # fmt: skip


async def _aiorobo_recv(size: str, n: int) -> None:
    from aiorobo import Node

    cls, _ = _message(size)
    async with _context() as ctx, Node("bench_recv", context=ctx) as node:
        sub = node.create_subscription(cls, "bench", qos=_qos())
        print("READY", flush=True)
        got, first = 0, 0.0
        async for _msg in sub:
            if not got:
                first = time.perf_counter()
            got += 1
            if got == n:
                break
        print(json.dumps({"rate": (n - 1) / (time.perf_counter() - first)}), flush=True)


async def _aiorobo_send(size: str, n: int) -> None:
    import anyio

    from aiorobo import Node

    cls, msg = _message(size)
    async with _context() as ctx, Node("bench_send", context=ctx) as node:
        pub = node.create_publisher(cls, "bench", qos=_qos())
        await pub.wait_for_subscribers(1, timeout=30)
        await anyio.sleep(0.3)
        for _ in range(n):
            await pub.publish(msg)
        await anyio.sleep(1.0)


async def _aiorobo_echo(size: str, n: int) -> None:
    from aiorobo import Node

    cls, _ = _message(size)
    async with _context() as ctx, Node("bench_echo", context=ctx) as node:
        sub = node.create_subscription(cls, "ping", qos=_qos())
        pub = node.create_publisher(cls, "pong", qos=_qos())
        print("READY", flush=True)
        done = 0
        async for msg in sub:
            await pub.publish(msg)
            done += 1
            if done == n:
                break


async def _aiorobo_ping(size: str, n: int) -> None:
    import anyio

    from aiorobo import Node

    cls, msg = _message(size)
    async with _context() as ctx, Node("bench_ping", context=ctx) as node:
        sub = node.create_subscription(cls, "pong", qos=_qos())
        pub = node.create_publisher(cls, "ping", qos=_qos())
        await pub.wait_for_subscribers(1, timeout=30)
        await sub.wait_for_publishers(1, timeout=30)
        await anyio.sleep(0.3)
        rtts = []
        for _ in range(n):
            t0 = time.perf_counter()
            await pub.publish(msg)
            await sub.receive()
            rtts.append(time.perf_counter() - t0)
        print(json.dumps({"rtt": statistics.median(rtts)}), flush=True)


ROLES = {
    "binding_recv": binding_recv,
    "binding_send": binding_send,
    "binding_echo": binding_echo,
    "binding_ping": binding_ping,
}
ASYNC_ROLES = {
    "aiorobo_recv": _aiorobo_recv,
    "aiorobo_send": _aiorobo_send,
    "aiorobo_echo": _aiorobo_echo,
    "aiorobo_ping": _aiorobo_ping,
    "floor_echo": _floor_echo,
    "floor_ping": _floor_ping,
}


#: the busy_poll row's option (seconds), as the Zenoh benchmark's
BUSY_POLL = 0.002


def _spawn(role: str, size: str, n: int) -> subprocess.Popen[str]:
    env = dict(os.environ)
    if role.startswith("busy_"):  # aiorobo with Context(..., busy_poll=BUSY_POLL)
        role, env["BENCH_DDS_BUSY_POLL"] = "aiorobo_" + role.removeprefix("busy_"), str(BUSY_POLL)
    return subprocess.Popen([sys.executable, __file__, "--role", role, size, str(n)],
                            stdout=subprocess.PIPE, text=True, env=env)  # fmt: skip


def _pair(kind: str, size: str, n: int, waiter: str, driver: str, key: str) -> float:
    waiting = _spawn(f"{kind}_{waiter}", size, n)
    assert waiting.stdout is not None
    assert waiting.stdout.readline().strip() == "READY"
    driving = _spawn(f"{kind}_{driver}", size, n)
    source = waiting if key == "rate" else driving
    assert source.stdout is not None
    result = json.loads(source.stdout.readline())[key]
    for p in (waiting, driving):
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    return float(result)


def _interleaved(kinds: tuple[str, ...], runs: int, measure: Any) -> dict[str, list[float]]:
    """``runs`` measurements of each kind, the kinds taking turns."""
    seen: dict[str, list[float]] = {kind: [] for kind in kinds}
    for _ in range(runs):
        for kind in kinds:
            seen[kind].append(measure(kind))
    return seen


def _spread(values: list[float], scale: float = 1.0, fmt: str = "{:.0f}") -> str:
    return "/".join(fmt.format(v * scale) for v in values)


def _load() -> str:
    return "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def _throughput(quick: bool, runs: int) -> None:
    for size, n in (
        ("64B", SMALL_N // (5 if quick else 1)),
        ("1MB", LARGE_N // (5 if quick else 1)),
    ):
        seen = _interleaved(
            ("binding", "aiorobo"),
            runs,
            lambda kind, size=size, n=n: _pair(kind, size, n, "recv", "send", "rate"),
        )
        rates = {kind: statistics.median(values) for kind, values in seen.items()}
        ratio = rates["aiorobo"] / rates["binding"]
        target = 1.0 if size == "64B" else 0.8
        print(
            f"throughput {size:>4}: aiorobo {rates['aiorobo']:10.0f} msg/s, binding IDL pair "
            f"{rates['binding']:10.0f} msg/s, ratio {ratio:.2f}x (target >= {target}x)  "
            f"[runs: aiorobo {_spread(seen['aiorobo'])}, pair {_spread(seen['binding'])}; "
            f"{_load()}]"
        )


def _round_trip(quick: bool, runs: int) -> None:
    n = RTT_N // (5 if quick else 1)
    seen = _interleaved(("binding", "floor", "aiorobo", "busy"), runs,
                        lambda kind: _pair(kind, "64B", n, "echo", "ping", "rtt"))  # fmt: skip
    rtts = {kind: statistics.median(values) for kind, values in seen.items()}
    ratio = rtts["aiorobo"] / rtts["binding"]
    print(f"round trip  64B: aiorobo {rtts['aiorobo'] * 1e6:8.0f} us, binding IDL pair "
          f"{rtts['binding'] * 1e6:8.0f} us, ratio {ratio:.2f}x (target <= 1.3x)  "
          f"[{_load()}]")  # fmt: skip
    print(
        f"  asyncio floor (the binding's listener waking an asyncio loop through an eventfd, "
        f"raw bytes, no aiorobo): {rtts['floor'] * 1e6:8.0f} us, "
        f"{rtts['floor'] / rtts['binding']:.2f}x the binding pair; aiorobo "
        f"{rtts['aiorobo'] / rtts['floor']:.2f}x the floor"
    )
    print(
        f"  with busy_poll={BUSY_POLL} (its own row, not the default): "
        f"{rtts['busy'] * 1e6:8.0f} us, {rtts['busy'] / rtts['binding']:.2f}x the binding pair"
    )
    per_run = [a / b for a, b in zip(seen["aiorobo"], seen["binding"], strict=True)]
    print(
        f"  runs (us): aiorobo {_spread(seen['aiorobo'], 1e6)}; pair "
        f"{_spread(seen['binding'], 1e6)}; floor {_spread(seen['floor'], 1e6)}; busy_poll "
        f"{_spread(seen['busy'], 1e6)}; "
        f"aiorobo / pair per run {_spread(per_run, fmt='{:.2f}')}"
    )


def main() -> None:
    args = sys.argv[1:]
    quick = "--quick" in args
    only = args[args.index("--only") + 1] if "--only" in args else ""
    if only not in ("", "throughput", "rtt"):
        sys.exit("--only takes throughput or rtt")
    throughput_runs = 1 if quick else RUNS
    rtt_runs = 1 if quick else RTT_RUNS
    if "--runs" in args:
        throughput_runs = rtt_runs = int(args[args.index("--runs") + 1])
    how = _isolate()
    print(f"DDS benchmark, two processes, loopback unicast only ({how}); medians of interleaved "
          f"runs ({throughput_runs} throughput, {rtt_runs} round trip); {_load()}")  # fmt: skip
    if only != "rtt":
        _throughput(quick, throughput_runs)
    if only != "throughput":
        _round_trip(quick, rtt_runs)


if __name__ == "__main__":
    if len(sys.argv) > 4 and sys.argv[1] == "--role":
        role, size, count = sys.argv[2], sys.argv[3], int(sys.argv[4])
        if role in ROLES:
            ROLES[role](size, count)
        else:
            import anyio

            anyio.run(ASYNC_ROLES[role], size, count)
    else:
        main()
