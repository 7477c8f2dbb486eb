"""aiorobo at BOTH ends of a Zenoh topic, against zenoh-python pairs (part of bench_zenoh.py).

Three processes: a loopback router (``aiorobo router``'s code), a sender and a receiver, each a
peer session connected to the router (tcp/127.0.0.1 only, multicast scouting off, shared memory
off). Pairs, measured interleaved:
  raw       zenoh-python put of ready CDR bytes (BLOCK) -> a callback that only counts;
  hand      rosbags serialize per message + BLOCK put -> rosbags decode in the callback
            (a hand-written zenoh-python program);
  aiorobo   ``await pub.publish(msg)`` -> ``async for msg in sub`` (RELIABLE, KEEP_ALL(1000),
            or KEEP_LAST(1000) with ``keep_last``).
  floor     (1 MB) the least a zenoh-python program does to hand a message to Python code: the
            CDR bytes built per message with one copy of the data (``b"".join``), BLOCK put ->
            ``to_bytes()`` and a numpy view of the data in the callback; with aiorobo's malloc
            settings (no page fault per sample). What aiorobo cannot beat with this binding.
Service round trips (``services``: AddTwoInts, one client process calling one server process
through the router), interleaved:
  raw       a blocking zenoh-python ``querier.get`` loop -> a queryable that replies inside its
            callback (echoing the request);
  floor     the cheapest asyncio program on zenoh-python doing what aiorobo with ``busy_poll``
            does: the client polls its get's FIFO reply channel from its loop, the server drains
            a FIFO queryable from its loop and replies from there (``struct`` for the CDR, the
            33-byte attachment both ways, aiorobo's key; each gives its core away between two
            looks, as a busy-polling loop must on 2 cores);
  aiorobo   ``await client.call(request, timeout=5)`` -> ``node.create_service`` handler, by
            default and with ``busy_poll=0.002`` at both ends.
The receiver counts from its first sample to its last; the sender says how many it sent, the
receiver how many it received and (aiorobo) how many its subscription counted as dropped.
Also: the CPU seconds one publisher spends per 100 k 64 B messages with no subscriber
(aiorobo KEEP_LAST against rosbags serialize + DROP put).

Run: python tests/benchmarks/bench_zenoh.py --both-ends [--quick]
Services alone (about 45 s): cd tests/benchmarks && python -c "import sys; sys.argv=['x'];
import zenoh_both_ends as z; z.services(9)"
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time
from typing import Any

HERE = __file__
#: KEEP_LAST runs: messages sent slowly after the burst (counted as sent)
TAIL = 20
#: the CDR bytes before a UInt8MultiArray's data (header, no dims, data_offset, length)
_FLOOR_PREFIX = 16
#: 1 MB runs: at least this many, of this many times bench_zenoh's count of 1 MB messages
LARGE_RUNS, LARGE_SCALE = 5, 3
#: service round trips: at least this many interleaved runs (a run's median swings with the
#: load by a third)
SERVICE_RUNS = 9


def _session(endpoint: str) -> Any:
    from aiorobo.transport.zenoh._config import session_config

    return session_config(
        connect=[endpoint], listen=["tcp/127.0.0.1:0"], extra={"scouting/delay": 0}
    )


def _message(size: str) -> Any:
    if size.startswith("image"):  # image1 / image8: a mono8 Image of 1 or 8 MB
        import numpy as np

        from interfaces.sensor_msgs.msg import Image

        side = 1000 if size == "image1" else 2000
        height = side if size == "image1" else 4000
        return Image(
            height=height,
            width=side,
            encoding="mono8",
            step=side,
            data=np.zeros(side * height, np.uint8),
        )
    if size == "small":
        from interfaces.std_msgs.msg import String

        return String(data="x" * 52)  # 64 bytes of CDR
    from interfaces.std_msgs.msg import UInt8MultiArray

    return UInt8MultiArray(data=bytes(1_000_000))


def _context(endpoint: str) -> dict[str, Any]:
    options: dict[str, Any] = {
        "connect": [endpoint],
        "listen": ["tcp/127.0.0.1:0"],
        "config": {"scouting/delay": 0},
    }
    if _SHM in sys.argv:
        options["shared_memory"] = True
    return options


def _qos(keep_last: bool) -> Any:
    from aiorobo import History, QoS

    return QoS(depth=1000, history=History.KEEP_LAST if keep_last else History.KEEP_ALL)


def _key(msg: Any) -> str:
    from aiorobo.transport.zenoh._keys import data_key, dds_type_name

    return data_key(0, "/bench", dds_type_name(msg.__ros_type__), msg.__ros_hash__)


def _usage() -> tuple[float, int]:
    """This process's CPU seconds and minor page faults so far."""
    import resource

    return time.process_time(), resource.getrusage(resource.RUSAGE_SELF).ru_minflt


# -- child processes ---------------------------------------------------------------------------


def receive(kind: str, size: str, endpoint: str, count: int, keep_last: bool) -> None:
    import threading

    msg = _message(size)
    stamps: list[float] = []
    cpu: list[tuple[float, int]] = []  # (CPU s, page faults) at the first sample and the last
    result = {"count": 0, "dropped": 0}
    if kind == "aiorobo":
        import logging

        import anyio

        from aiorobo import Context, Node

        class Malformed(logging.Handler):  # samples the subscription dropped as malformed
            count = 0

            def emit(self, record: logging.LogRecord) -> None:
                if "malformed" in record.getMessage():
                    Malformed.count += 1

        logging.getLogger("aiorobo.transport.zenoh").addHandler(Malformed())
        valid = {"x" * 52, "y" * 52}  # what the sender sends (64 B: the burst and the tail)

        async def run() -> None:
            ctx = Context("zenoh", **_context(endpoint))
            async with ctx, Node("sink", context=ctx) as node:
                sub = node.create_subscription(type(msg), "bench", qos=_qos(keep_last))
                print("ready", flush=True)
                n, last, tail_count, corrupt = 0, [time.perf_counter()], [0], [0]
                seen = [last[0]]  # any message, tail included (for the watchdog)

                async def watchdog(scope: anyio.CancelScope) -> None:
                    while time.perf_counter() - max(last[0], seen[0]) < (60 if n == 0 else 2):
                        await anyio.sleep(0.25)
                    scope.cancel()

                async with anyio.create_task_group() as tg:
                    tg.start_soon(watchdog, tg.cancel_scope)
                    async for got in sub:  # (KEEP_LAST: until 2 s pass without a message)
                        n += 1
                        now = seen[0] = time.perf_counter()
                        if n == 1:
                            stamps.append(now)
                            cpu.append(_usage())
                        if size == "small" and got.data not in valid:
                            corrupt[0] += 1
                        if keep_last and got.data[:1] == "y":  # the tail: not timed
                            tail_count[0] += 1
                        else:
                            last[0] = now
                        if n == count and not keep_last:
                            break
                    tg.cancel_scope.cancel()
                stamps.append(last[0])
                cpu.append(_usage())
                result["count"], result["dropped"] = n, sub.statistics().dropped
                result["timed"] = n - tail_count[0]
                result["malformed"], result["corrupt"] = Malformed.count, corrupt[0]

        anyio.run(run)
    else:
        import zenoh

        session = zenoh.open(_session(endpoint))
        decode: Any = None
        if kind == "floor":  # the least a program can do to hand the payload to Python
            import numpy as np

            from aiorobo.transport.zenoh._allocator import keep_large_buffers

            keep_large_buffers()  # the same malloc settings as aiorobo's (no page fault per MB)

            decode = lambda data: np.frombuffer(data, np.uint8, offset=_FLOOR_PREFIX)  # noqa: E731
        elif kind == "hand":
            from rosbags.typesys import Stores, get_typestore

            store = get_typestore(Stores.ROS2_JAZZY)
            name = msg.__ros_type__
            decode = lambda data: store.deserialize_cdr(data, name)  # noqa: E731
        done = threading.Event()
        n = [0]

        def on_sample(sample: zenoh.Sample) -> None:
            if decode is not None:
                decode(sample.payload.to_bytes())
            n[0] += 1
            if n[0] == 1:
                stamps.append(time.perf_counter())
                cpu.append(_usage())
            if n[0] == count:
                stamps.append(time.perf_counter())
                cpu.append(_usage())
                done.set()

        sub = session.declare_subscriber(
            _key(msg), zenoh.handlers.Callback(on_sample, indirect=False)
        )
        print("ready", flush=True)
        done.wait(120)
        result["count"] = n[0]
        del sub
    seconds = stamps[-1] - stamps[0] if len(stamps) == 2 else float("inf")
    used = (cpu[-1][0] - cpu[0][0], cpu[-1][1] - cpu[0][1]) if len(cpu) == 2 else (0.0, 0)
    print(json.dumps({"seconds": seconds, "cpu": used[0], "faults": used[1], **result}), flush=True)


def send(kind: str, size: str, endpoint: str, count: int, keep_last: bool) -> None:
    """Send ``count`` messages (after the receiver is matched); print how many and the CPU s."""
    msg = _message(size)
    if kind == "aiorobo":
        import anyio

        from aiorobo import Context, Node

        async def run() -> tuple[float, int]:
            ctx = Context("zenoh", **_context(endpoint))
            async with ctx, Node("src", context=ctx) as node:
                pub = node.create_publisher(type(msg), "bench", qos=_qos(keep_last))
                if endpoint_has_peer():
                    await pub.wait_for_subscribers(1, timeout=30)
                await anyio.sleep(0.3)
                start = _usage()
                for _ in range(count):
                    await pub.publish(msg)
                end = _usage()
                usage = (end[0] - start[0], end[1] - start[1])
                if keep_last and endpoint_has_peer():
                    # a loss is seen as a gap in the sequence numbers once a later sample
                    # arrives: a few slow ones after the burst reveal losses at its tail
                    await anyio.sleep(0.5)
                    tail = type(msg)(data="y" * len(msg.data))
                    for _ in range(TAIL):
                        await pub.publish(tail)
                        await anyio.sleep(0.05)
                return usage

        cpu, faults = anyio.run(run)
        count += TAIL if keep_last and endpoint_has_peer() else 0
    else:
        import zenoh

        session = zenoh.open(_session(endpoint))
        block = kind != "hand-drop"
        pub = session.declare_publisher(
            _key(msg),
            congestion_control=getattr(zenoh.CongestionControl, "BLOCK" if block else "DROP"),
        )
        time.sleep(0.8)
        pack = __import__("struct").Struct("<qqB16s").pack
        gid = bytes(16)
        put = pub.put
        start = _usage()
        if kind == "raw":
            from aiorobo import serialize

            payload = serialize(msg)
            for seq in range(1, count + 1):
                put(payload, attachment=pack(seq, time.time_ns(), 16, gid))
        elif kind == "floor":  # the CDR bytes built per message with one copy of the data
            from aiorobo import serialize
            from aiorobo.transport.zenoh._allocator import keep_large_buffers

            keep_large_buffers()

            prefix, data = serialize(msg)[:_FLOOR_PREFIX], msg.data
            for seq in range(1, count + 1):
                put(b"".join((prefix, data)), attachment=pack(seq, time.time_ns(), 16, gid))
        else:
            from rosbags.typesys import Stores, get_typestore

            store = get_typestore(Stores.ROS2_JAZZY)
            name = msg.__ros_type__
            cls = store.types[name]
            value = cls(data=msg.data) if size == "small" else None
            if value is None:
                import numpy as np

                layout = store.types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
                value = cls(layout=layout, data=np.zeros(1_000_000, np.uint8))
            for seq in range(1, count + 1):
                put(
                    bytes(store.serialize_cdr(value, name)),
                    attachment=pack(seq, time.time_ns(), 16, gid),
                )
        end = _usage()
        cpu, faults = end[0] - start[0], end[1] - start[1]
        time.sleep(1.0)
        session.close()
    print(json.dumps({"sent": count, "cpu": cpu, "faults": faults}), flush=True)


def serve(kind: str, endpoint: str) -> None:
    """A service server child: raw zenoh-python queryable, or aiorobo (``aiorobo-poll``:
    with busy_poll=0.002)."""
    from aiorobo.transport.zenoh._keys import data_key, dds_type_name
    from interfaces.example_interfaces.srv import AddTwoInts

    key = data_key(0, "/add", dds_type_name(AddTwoInts.__ros_type__), AddTwoInts.__ros_hash__)
    if kind == "raw":
        import threading

        import zenoh

        session = zenoh.open(_session(endpoint))

        def on_query(query: zenoh.Query) -> None:
            query.reply(key, query.payload or b"", attachment=query.attachment)

        queryable = session.declare_queryable(
            key, zenoh.handlers.Callback(on_query, indirect=False), complete=True
        )
        print("ready", flush=True)
        threading.Event().wait(120)
        del queryable
        return
    if kind == "floor":
        import asyncio

        asyncio.run(_floor_server(endpoint, key))
        return
    import anyio

    from aiorobo import Context, Node

    async def run() -> None:
        options = _context(endpoint)
        if kind == "aiorobo-poll":
            options["busy_poll"] = 0.002
        ctx = Context("zenoh", **options)
        async with ctx, Node("server", context=ctx) as node:

            async def add(request: Any) -> Any:
                return AddTwoInts.Response(sum=request.a + request.b)

            node.create_service(AddTwoInts, "add", add)
            print("ready", flush=True)
            await anyio.sleep(120)

    anyio.run(run)


#: AddTwoInts in CDR: the request (header, a, b) and the response (header, sum)
_REQUEST, _RESPONSE = __import__("struct").Struct("<4sqq"), __import__("struct").Struct("<4sq")


async def _floor_server(endpoint: str, key: str) -> None:
    """The services floor's server: an asyncio loop that drains a FIFO queryable (filled in
    Rust, no Python on Zenoh's thread) and answers each query from the loop, giving its core
    away between two looks as a busy-polling loop must on 2 cores; the request decoded and
    the response encoded with ``struct``, the reply's attachment packed per reply."""
    import asyncio
    import os

    import zenoh

    from aiorobo.transport.zenoh._attachment import pack_attachment

    session = zenoh.open(_session(endpoint))
    queryable = session.declare_queryable(key, zenoh.handlers.FifoChannel(1024), complete=True)
    try_recv, sched_yield = queryable.handler.try_recv, os.sched_yield
    unpack, pack = _REQUEST.unpack, _RESPONSE.pack
    print("ready", flush=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        query = try_recv()
        if query is None:
            sched_yield()
            await asyncio.sleep(0)
            continue
        payload, attachment = query.payload, query.attachment
        assert payload is not None and attachment is not None
        header, a, b = unpack(payload.to_bytes())
        seq = int.from_bytes(attachment.to_bytes()[:8], "little")
        query.reply(
            key, pack(header, a + b), attachment=pack_attachment(seq, time.time_ns(), bytes(16))
        )
        query.drop()


async def _floor_client(endpoint: str, key: str, rounds: int) -> list[float]:
    """The services floor's client: an asyncio loop that sends each request through one
    querier (ALL_COMPLETE, no consolidation, as aiorobo's) into a FIFO reply channel and polls
    it from the loop, giving its core away between two looks; the response decoded."""
    import asyncio
    import os

    import zenoh

    from aiorobo import serialize
    from aiorobo.transport.zenoh._attachment import pack_attachment
    from interfaces.example_interfaces.srv import AddTwoInts

    session = zenoh.open(_session(endpoint))
    querier = session.declare_querier(
        key, target=zenoh.QueryTarget.ALL_COMPLETE, consolidation=zenoh.ConsolidationMode.NONE
    )
    payload = serialize(AddTwoInts.Request(a=1, b=2))
    gid, sched_yield, unpack = bytes(16), os.sched_yield, _RESPONSE.unpack
    await asyncio.sleep(0.5)
    rtts = []
    for seq in range(1, rounds + 51):
        start = time.perf_counter()
        replies = querier.get(
            zenoh.handlers.FifoChannel(4),
            payload=payload,
            attachment=pack_attachment(seq, time.time_ns(), gid),
        )
        reply = replies.try_recv()
        while reply is None:
            sched_yield()
            await asyncio.sleep(0)
            reply = replies.try_recv()
        ok = reply.ok
        assert ok is not None
        unpack(ok.payload.to_bytes())
        rtts.append(time.perf_counter() - start)
    session.close()
    return rtts


def call_rtt(kind: str, rounds: int) -> float:
    """Median service round trip (µs) against a server child of ``kind``."""
    from aiorobo.tools.reliability.soak import free_port, router_process
    from aiorobo.transport.zenoh._attachment import pack_attachment
    from aiorobo.transport.zenoh._keys import data_key, dds_type_name
    from interfaces.example_interfaces.srv import AddTwoInts

    with router_process(free_port()) as endpoint:
        server = _child("serve", kind, endpoint)
        try:
            assert server.stdout is not None and server.stdout.readline().startswith("ready")
            if kind == "raw":
                import zenoh

                from aiorobo import serialize

                session = zenoh.open(_session(endpoint))
                name = AddTwoInts.__ros_type__
                key = data_key(0, "/add", dds_type_name(name), AddTwoInts.__ros_hash__)
                querier = session.declare_querier(key)
                payload = serialize(AddTwoInts.Request(a=1, b=2))
                time.sleep(0.5)
                rtts = []
                for seq in range(1, rounds + 51):
                    start = time.perf_counter()
                    replies = querier.get(
                        payload=payload, attachment=pack_attachment(seq, 0, bytes(16))
                    )
                    for _ in replies:
                        pass
                    rtts.append(time.perf_counter() - start)
                session.close()
                return statistics.median(rtts[50:]) * 1e6
            if kind == "floor":
                import asyncio

                name = AddTwoInts.__ros_type__
                key = data_key(0, "/add", dds_type_name(name), AddTwoInts.__ros_hash__)
                rtts = asyncio.run(_floor_client(endpoint, key, rounds))
                return statistics.median(rtts[50:]) * 1e6
            import anyio

            from aiorobo import Context, Node

            async def run() -> float:
                options = _context(endpoint)
                if kind == "aiorobo-poll":
                    options["busy_poll"] = 0.002
                ctx = Context("zenoh", **options)
                async with ctx, Node("client", context=ctx) as node:
                    client = node.create_client(AddTwoInts, "add")
                    assert await client.wait_for_service(timeout=30)
                    request = AddTwoInts.Request(a=1, b=2)
                    rtts = []
                    for _ in range(rounds + 50):
                        start = time.perf_counter()
                        await client.call(request, timeout=5)
                        rtts.append(time.perf_counter() - start)
                    return statistics.median(rtts[50:]) * 1e6

            return anyio.run(run)
        finally:
            server.kill()
            server.wait()


def services(runs: int, rounds: int = 1000) -> None:
    """Print service round trips: raw zenoh-python querier/queryable against aiorobo."""
    kinds = ("raw", "floor", "aiorobo", "aiorobo-poll")
    rtts: dict[str, list[float]] = {k: [] for k in kinds}
    for _ in range(runs):
        for kind in kinds:
            rtts[kind].append(call_rtt(kind, rounds))
    med = {k: statistics.median(v) for k, v in rtts.items()}
    print(
        f" service round trip median (µs), AddTwoInts, {runs} interleaved runs of {rounds} "
        f"calls: raw {_spread(rtts['raw'])}  floor {_spread(rtts['floor'])}  aiorobo "
        f"{_spread(rtts['aiorobo'])}  aiorobo busy_poll=0.002 {_spread(rtts['aiorobo-poll'])}"
        f"\n       -> aiorobo {med['aiorobo'] / med['raw']:.2f}x raw; with busy_poll "
        f"{med['aiorobo-poll'] / med['raw']:.2f}x raw, {med['aiorobo-poll'] / med['floor']:.2f}x "
        f"the floor; the floor {med['floor'] / med['raw']:.2f}x raw"
    )


_NO_PEER = "--no-peer"
_SHM = "--shm"


def endpoint_has_peer() -> bool:
    return _NO_PEER not in sys.argv


# -- the driver --------------------------------------------------------------------------------


def _child(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, HERE, *args], stdout=subprocess.PIPE, text=True)


def pair(
    kind: str, size: str, count: int, *, keep_last: bool = False, shm: bool = False
) -> dict[str, float]:
    """One run of a sender/receiver pair of ``kind`` through a fresh router."""
    from aiorobo.tools.reliability.soak import free_port, router_process

    flag = (["--keep-last"] if keep_last else []) + ([_SHM] if shm else [])
    with router_process(free_port()) as endpoint:
        rx = _child("receive", kind, size, endpoint, str(count), *flag)
        assert rx.stdout is not None
        assert rx.stdout.readline().startswith("ready")
        tx = _child("send", kind, size, endpoint, str(count), *flag)
        assert tx.stdout is not None
        try:
            got = json.loads(rx.stdout.readline())
            sent = json.loads(tx.stdout.readline())
        finally:
            for proc in (tx, rx):
                proc.kill()
                proc.wait()
    return {
        "rate": got.get("timed", got["count"]) / got["seconds"],
        "received": got["count"],
        "dropped": got["dropped"],
        "sent": sent["sent"],
        # aiorobo: samples its subscription dropped as malformed (logged), and messages
        # delivered with other contents than were sent (64 B)
        "bad": got.get("malformed", 0) + got.get("corrupt", 0),
    }


def publisher_cpu(kind: str, count: int) -> float:
    """CPU seconds per 100 k messages of one publisher alone (no subscriber, 64 B, KEEP_LAST)."""
    from aiorobo.tools.reliability.soak import free_port, router_process

    with router_process(free_port()) as endpoint:
        tx = _child("send", kind, "small", endpoint, str(count), "--keep-last", _NO_PEER)
        assert tx.stdout is not None
        try:
            sent = json.loads(tx.stdout.readline())
        finally:
            tx.kill()
            tx.wait()
    return float(sent["cpu"]) * 100_000 / count


def shared_memory(runs: int) -> None:
    """Print 1 MB and 8 MB images, aiorobo to aiorobo, with and without shared memory."""
    print(
        "\nImages aiorobo -> aiorobo (KEEP_ALL(1000), 2 processes, loopback router), "
        f"Context(shared_memory=True) on both ends or not, median (min-max) of {runs} runs"
    )
    for size, count, label in (("image1", 300, "1 MB"), ("image8", 60, "8 MB")):
        rates: dict[str, list[float]] = {"off": [], "on": []}
        lost = 0
        for _ in range(runs):
            for mode, values in rates.items():
                result = pair("aiorobo", size, count, shm=mode == "on")
                values.append(result["rate"])
                lost += int(result["sent"] - result["received"])
        med = {k: statistics.median(v) for k, v in rates.items()}
        print(
            f"{label:>5} images/s: SHM off {_spread(rates['off'])}  SHM on {_spread(rates['on'])}"
            f" -> {med['on'] / med['off']:.2f}x with shared memory ({lost} lost)"
        )


def _spread(values: list[float]) -> str:
    return f"{statistics.median(values):.0f} ({min(values):.0f}-{max(values):.0f})"


def run(runs: int, small_n: int, large_n: int) -> None:
    """Print the both-ends figures."""
    print(
        "\naiorobo at BOTH ends: 3 processes (loopback router, sender, receiver), "
        f"SHM off, median (min-max) of {runs} interleaved runs"
    )
    # 1 MB: a run lasts about a second, so the figure swings with the load: more messages and
    # more runs (the same for every pair)
    large_runs = 1 if runs == 1 else max(runs, LARGE_RUNS)
    for size, count, kinds, n_runs in (
        ("small", small_n, ("raw", "hand", "aiorobo"), runs),
        ("large", large_n * LARGE_SCALE, ("raw", "floor", "aiorobo"), large_runs),
    ):
        rates: dict[str, list[float]] = {k: [] for k in kinds}
        lost = bad = 0
        for _ in range(n_runs):
            for kind in kinds:
                result = pair(kind, size, count)
                rates[kind].append(result["rate"])
                if kind == "aiorobo":
                    lost += int(result["sent"] - result["received"])
                    bad += int(result["bad"])
        med = {k: statistics.median(v) for k, v in rates.items()}
        label = "64 B" if size == "small" else "1 MB"
        print(
            f"{label:>5} KEEP_ALL(1000) msgs/s, {count} per run, {n_runs} runs: "
            + "  ".join(f"{k} {_spread(v)}" for k, v in rates.items())
            + f"  ({lost} of {n_runs * count} lost, {bad} malformed)"
        )
        line = f"       -> aiorobo {med['aiorobo'] / med['raw']:.2f}x raw"
        if "hand" in med:
            line += f", {med['aiorobo'] / med['hand']:.2f}x hand-written"
        if "floor" in med:
            each = sorted(a / r for a, r in zip(rates["aiorobo"], rates["raw"], strict=True))
            line += (
                f" (run by run {each[0]:.2f}-{each[-1]:.2f}x); the floor "
                f"{med['floor'] / med['raw']:.2f}x raw, aiorobo "
                f"{med['aiorobo'] / med['floor']:.2f}x the floor"
            )
        print(line)
    delivered: dict[str, list[float]] = {"hand": [], "aiorobo": []}
    exact = []
    bad = 0
    for _ in range(runs):
        delivered["hand"].append(pair("hand", "small", small_n)["rate"])
        result = pair("aiorobo", "small", small_n, keep_last=True)
        delivered["aiorobo"].append(result["rate"])
        exact.append((result["sent"], result["received"], result["dropped"]))
        bad += int(result["bad"])
    ratio = statistics.median(delivered["aiorobo"]) / statistics.median(delivered["hand"])
    accounts = ", ".join(
        f"{int(s)} = {int(r)} + {int(d)}{'' if s == r + d else ' (MISMATCH)'}" for s, r, d in exact
    )
    print(
        f" 64 B KEEP_LAST(1000) delivered msgs/s: hand {_spread(delivered['hand'])}  aiorobo "
        f"{_spread(delivered['aiorobo'])} -> {ratio:.2f}x hand-written; sent = received + "
        f"dropped: {accounts}; {bad} malformed"
    )
    cpu: dict[str, list[float]] = {"hand-drop": [], "aiorobo": []}
    for _ in range(runs):
        for kind, values in cpu.items():
            values.append(publisher_cpu(kind, small_n))
    med = {k: statistics.median(v) for k, v in cpu.items()}
    print(
        f" publisher alone, 64 B KEEP_LAST, no subscriber, CPU s per 100 k: hand "
        f"{med['hand-drop']:.2f} ({min(cpu['hand-drop']):.2f}-{max(cpu['hand-drop']):.2f})  "
        f"aiorobo {med['aiorobo']:.2f} ({min(cpu['aiorobo']):.2f}-{max(cpu['aiorobo']):.2f}) "
        f"-> {med['aiorobo'] / med['hand-drop']:.2f}x hand-written"
    )
    services(1 if runs == 1 else max(runs, SERVICE_RUNS))


if __name__ == "__main__":
    keep_last = "--keep-last" in sys.argv
    if sys.argv[1] == "receive":
        receive(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]), keep_last)
    elif sys.argv[1] == "serve":
        serve(sys.argv[2], sys.argv[3])
    elif sys.argv[1] == "send":
        send(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]), keep_last)
