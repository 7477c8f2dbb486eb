"""The testing toolkit's figures: replay on virtual time, injected loss and delay, and the cost
of the fault layer with no rule in force.

1. Replay of a 60 s bag (1 kHz IMU + 10 Hz LaserScan + 30 Hz small Image: 62,400 messages)
   through a two-node pipeline (a filter node republishes each message's stamp on /stamps, a
   monitor node keeps them) on a VirtualClock: wall time (target <= 2 s; the median of 3 runs
   interleaved with the floor: the same bag read and decoded the same way through the same
   pipeline of bare asyncio tasks, no runtime) and identical outputs on every run.
2. Loss p=0.2 over 10,000 messages: the drops fall within the binomial 99.9% bounds, and the
   same seed drops the same messages.
3. Delay 50 ms with 10 ms jitter over 10,000 messages: the measured (virtual) mean and spread of
   the arrival delays are within 5% of the requested ones.
4. The fault layer with no rule in force against the same 1 -> 1 run on the bare memory
   transport (KEEP_ALL depth 100, 100,000 small messages), interleaved, best of 7 each:
   target ratio <= 1.05.

Run: python tests/benchmarks/bench_faults.py [--quick]
"""

from __future__ import annotations

import asyncio
import math
import statistics
import sys
import tempfile
import time
from collections import deque
from pathlib import Path
from typing import Any

import anyio

import aiorobo
from aiorobo import Context, Node, QoS, Reliability
from aiorobo.bag import BagWriter
from aiorobo.qos import History
from aiorobo.testing import Faults, VirtualClock, replay

QUICK = "--quick" in sys.argv
NS = 1_000_000_000
START = 1_700_000_000 * NS
SECONDS = 10 if QUICK else 60
REPLAY_REPEATS = 3
LOSS_N = 10_000
COST_N, COST_REPEATS = (30_000, 3) if QUICK else (100_000, 7)
BEST_EFFORT = QoS(depth=100_000, reliability=Reliability.BEST_EFFORT)


# -- 1. replay ---------------------------------------------------------------------------------


def _write_bag(path: Path) -> int:
    from interfaces.sensor_msgs.msg import Image, Imu, LaserScan

    writer = BagWriter(path, compression="none")
    streams: list[tuple[str, Any, float, Any]] = []
    for topic, cls, hz in (
        ("/imu", Imu, 1000.0),
        ("/scan", LaserScan, 10.0),
        ("/image", Image, 30.0),
    ):
        key = writer.add_topic(
            topic,
            aiorobo.type_name(cls),
            aiorobo.message_definition(cls),
            type_hash=aiorobo.type_hash(cls),
        )
        streams.append((topic, cls, hz, key))
    records: list[tuple[int, int, bytes]] = []
    for topic, cls, hz, key in streams:
        for n in range(round(SECONDS * hz)):
            stamp = START + round(n * NS / hz)
            msg = cls()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, NS)
            if topic == "/image":
                msg.height, msg.width, msg.encoding, msg.step = 4, 4, "mono8", 4
                msg.data = bytes(16)
            elif topic == "/scan":
                msg.ranges = [1.0] * 36
            records.append((stamp, key, aiorobo.serialize(msg)))
    records.sort()
    for stamp, key, data in records:
        writer.write(key, data, stamp)
    writer.close()
    return len(records)


async def _replay_pipeline(bag: Path) -> tuple[list[tuple[str, int, int]], float, float]:
    """(topic, stamp ns, virtual ns) per output of the monitor, the wall time and the CPU time
    of the replay."""
    from interfaces.builtin_interfaces.msg import Time
    from interfaces.sensor_msgs.msg import Image, Imu, LaserScan

    clock = VirtualClock()
    outputs: list[tuple[str, int, int]] = []
    async with (
        Context(clock=clock) as ctx,
        Node("filter", context=ctx) as stage,
        Node("monitor", context=ctx) as monitor,
    ):
        stamps = {
            t: stage.create_publisher(Time, f"/stamps{t}", qos=10_000)
            for t in ("/imu", "/scan", "/image")
        }
        inputs = [
            (stage.create_subscription(cls, topic, qos=10_000), stamps[topic])
            for topic, cls in (("/imu", Imu), ("/scan", LaserScan), ("/image", Image))
        ]
        watched = [
            (t, monitor.create_subscription(Time, f"/stamps{t}", qos=10_000)) for t in stamps
        ]

        async def relay(sub: Any, pub: Any) -> None:
            async for msg in sub:
                await pub.publish(msg.header.stamp)

        async def watch(topic: str, sub: Any) -> None:
            async for stamp in sub:
                outputs.append((topic, stamp.sec * NS + stamp.nanosec, clock.now_ns()))

        async with anyio.create_task_group() as tg:
            for sub, pub in inputs:
                tg.start_soon(relay, sub, pub)
            for topic, watched_sub in watched:
                tg.start_soon(watch, topic, watched_sub)
            start, cpu = time.perf_counter(), time.process_time()
            await replay(bag, ctx, clock=clock)
            wall, cpu = time.perf_counter() - start, time.process_time() - cpu
            tg.cancel_scope.cancel()
    return outputs, wall, cpu


async def _replay_floor(bag: Path) -> tuple[list[tuple[str, int, int]], float, float]:
    """The floor: the same work with no runtime. The bag read and decoded the same way, the
    same three relays and three watchers as bare asyncio tasks over deques and futures, a
    clock set to each recorded time, and a driver that knows its pipeline: it waits for the
    watchers to have seen every message of an instant (no idleness to find out)."""
    from aiorobo.bag import read

    loop = asyncio.get_running_loop()
    now = 0
    outputs: list[tuple[str, int, int]] = []
    waiting: list[int] = [0]  # outputs the driver still waits for
    driver: list[asyncio.Future[None] | None] = [None]

    class Queue:
        def __init__(self) -> None:
            self.items: deque[Any] = deque()
            self.reader: asyncio.Future[None] | None = None

        def put(self, item: Any) -> None:
            self.items.append(item)
            if self.reader is not None:
                self.reader.set_result(None)
                self.reader = None

        async def get(self) -> Any:
            while not self.items:
                self.reader = loop.create_future()
                await self.reader
            return self.items.popleft()

    topics = ("/imu", "/scan", "/image")
    inputs = {t: Queue() for t in topics}
    stamps = {t: Queue() for t in topics}

    async def relay(source: Queue, sink: Queue) -> None:
        while True:
            sink.put((await source.get()).header.stamp)

    async def watch(topic: str, source: Queue) -> None:
        while True:
            stamp = await source.get()
            outputs.append((topic, stamp.sec * NS + stamp.nanosec, now))
            waiting[0] -= 1
            if not waiting[0] and driver[0] is not None:
                driver[0].set_result(None)
                driver[0] = None

    tasks = [asyncio.ensure_future(relay(inputs[t], stamps[t])) for t in topics]
    tasks += [asyncio.ensure_future(watch(t, stamps[t])) for t in topics]
    await asyncio.sleep(0)
    start, cpu = time.perf_counter(), time.process_time()
    instant = None
    for topic, msg, log_time in read(bag):
        if log_time != instant:
            if waiting[0]:
                done = driver[0] = loop.create_future()
                await done
            instant = now = log_time
        waiting[0] += 1
        inputs[topic].put(msg)
    if waiting[0]:
        done = driver[0] = loop.create_future()
        await done
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    for task in tasks:
        task.cancel()
    return outputs, wall, cpu


async def bench_replay() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "sensors"
        count = _write_bag(bag)
        runs: list[list[tuple[str, int, int]]] = []
        walls: list[float] = []
        cpus: list[float] = []
        floors: list[float] = []
        floor_cpus: list[float] = []
        for repeat in range(REPLAY_REPEATS):  # interleaved, each going first every other time
            for kind in ("floor", "aiorobo") if repeat % 2 else ("aiorobo", "floor"):
                if kind == "floor":
                    floor_outputs, floor_wall, floor_cpu = await _replay_floor(bag)
                    floors.append(floor_wall)
                    floor_cpus.append(floor_cpu)
                    continue
                outputs, wall, cpu = await _replay_pipeline(bag)
                runs.append(outputs)
                walls.append(wall)
                cpus.append(cpu)
    complete = len(runs[0]) == count
    identical = all(run == runs[0] for run in runs)
    same_as_floor = sorted(floor_outputs) == sorted(runs[0])
    wall, floor = statistics.median(walls), statistics.median(floors)
    cpu, floor_cpu = statistics.median(cpus), statistics.median(floor_cpus)
    print(
        f"replay: {SECONDS} s bag, {count} messages through filter -> monitor on a VirtualClock, "
        f"median of {REPLAY_REPEATS} interleaved: {wall:.2f} s wall "
        f"({', '.join(f'{w:.2f}' for w in walls)}; CPU {cpu:.2f} s; "
        f"target <= 2 s for 60 s); the floor (same bag, read and decoded the same way, bare "
        f"asyncio tasks, no runtime) {floor:.2f} s ({', '.join(f'{f:.2f}' for f in floors)}; "
        f"CPU {floor_cpu:.2f} s): ratio {wall / floor:.2f} (CPU {cpu / floor_cpu:.2f}); "
        f"outputs complete: {complete}, identical on all runs: "
        f"{identical}, the floor's the same: {same_as_floor}"
    )


# -- 2. loss, 3. delay ---------------------------------------------------------------------------


async def _lossy_run(seed: int) -> tuple[list[int], int]:
    from interfaces.std_msgs.msg import UInt32

    clock = VirtualClock()
    async with Faults(clock=clock) as faults:
        ctx = faults.context()
        async with ctx, Node("a", context=ctx) as a, Node("b", context=ctx) as b:
            pub = a.create_publisher(UInt32, "/data", qos=10)
            sub = b.create_subscription(UInt32, "/data", qos=BEST_EFFORT)
            faults.topic("/data", loss=0.2, seed=seed)
            for i in range(LOSS_N):
                pub.publish_nowait(UInt32(data=i))
            got = [m.data for m in _drain(sub)]
            return got, sub.statistics().dropped


def _drain(sub: Any) -> list[Any]:
    out = []
    while True:
        try:
            out.append(sub.receive_nowait())
        except aiorobo.WouldBlock:
            return out


def _binomial_bounds(n: int, p: float, z: float = 3.2905) -> tuple[float, float]:
    """The two-sided 99.9% interval of a binomial count (normal approximation)."""
    mean, sd = n * p, math.sqrt(n * p * (1 - p))
    return mean - z * sd, mean + z * sd


async def bench_loss() -> None:
    got, dropped = await _lossy_run(seed=7)
    again, dropped_again = await _lossy_run(seed=7)
    low, high = _binomial_bounds(LOSS_N, 0.2)
    print(
        f"loss p=0.2 over {LOSS_N}: {dropped} dropped (99.9% bounds {low:.0f}..{high:.0f}: "
        f"{'within' if low <= dropped <= high else 'OUTSIDE'}); counted = not received: "
        f"{dropped == LOSS_N - len(got)}; same seed, same drops: "
        f"{got == again and dropped == dropped_again}"
    )


async def bench_delay() -> None:
    from interfaces.std_msgs.msg import UInt32

    clock = VirtualClock()
    delays: list[float] = []
    async with Faults(clock=clock) as faults:
        ctx = faults.context()
        async with ctx, Node("a", context=ctx) as a, Node("b", context=ctx) as b:
            pub = a.create_publisher(UInt32, "/data", qos=10)
            sub = b.create_subscription(UInt32, "/data", qos=BEST_EFFORT)
            faults.topic("/data", delay=0.05, jitter=0.01, seed=3)
            sent: dict[int, int] = {}

            async def arrivals() -> None:  # runs at each arrival's virtual time
                async for msg in sub:
                    delays.append((clock.now_ns() - sent[msg.data]) / NS)

            async with anyio.create_task_group() as tg:
                tg.start_soon(arrivals)
                for i in range(LOSS_N):
                    sent[i] = clock.now_ns()
                    pub.publish_nowait(UInt32(data=i))
                    await clock.advance(0.001)
                await clock.advance(1.0)
                tg.cancel_scope.cancel()
    mean, spread = statistics.fmean(delays), statistics.pstdev(delays)
    print(
        f"delay 50 ms ± 10 ms over {len(delays)}: mean {mean * 1000:.2f} ms "
        f"({abs(mean - 0.05) / 0.05:.1%} off), spread {spread * 1000:.2f} ms "
        f"({abs(spread - 0.01) / 0.01:.1%} off; target within 5%)"
    )


# -- 4. cost with no rule ------------------------------------------------------------------------


async def _one_to_one(context: Context, items: list[Any]) -> float:
    from interfaces.std_msgs.msg import String

    qos = QoS(depth=100, history=History.KEEP_ALL)
    async with context as ctx, Node("bench", context=ctx) as node:
        pub = node.create_publisher(String, "bench", qos=qos)
        sub = node.create_subscription(String, "bench", qos=qos)
        received = 0

        async def consume() -> None:
            nonlocal received
            async for _ in sub:
                received += 1
                if received == len(items):
                    return

        start = time.perf_counter()
        async with anyio.create_task_group() as tg:
            tg.start_soon(consume)
            for item in items:
                await pub.publish(item)
        return time.perf_counter() - start


async def bench_cost() -> None:
    from interfaces.std_msgs.msg import String

    items = [String(data=f"m{i}") for i in range(COST_N)]
    bare: list[float] = []
    wrapped: list[float] = []
    for repeat in range(COST_REPEATS):  # interleaved, each going first every other time
        for kind in ("bare", "wrapped") if repeat % 2 else ("wrapped", "bare"):
            if kind == "bare":
                bare.append(await _one_to_one(Context("memory"), items))
                continue
            async with Faults() as faults:
                wrapped.append(await _one_to_one(faults.context(), items))
    ratio = min(wrapped) / min(bare)
    print(
        f"1 -> 1, {COST_N} messages, best of {COST_REPEATS} interleaved: memory "
        f"{COST_N / min(bare):,.0f} msg/s, through Faults with no rule "
        f"{COST_N / min(wrapped):,.0f} msg/s: cost ratio {ratio:.3f} (target <= 1.05)"
    )


async def main() -> None:
    await bench_replay()
    await bench_loss()
    await bench_delay()
    await bench_cost()


if __name__ == "__main__":
    anyio.run(main)
