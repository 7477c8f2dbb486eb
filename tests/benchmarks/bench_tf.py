"""tf: lookups, ingest, waiting-lookup latency and point-cloud transforms, each against a
baseline measured in the same run.

1. Lookup on a 5-link chain with interpolation (every link dynamic, 500 samples at 50 Hz,
   random query times between samples): ``lookup_pose`` (the tuple hot path),
   ``lookup_transform_core`` (a TransformStamped) and ``await lookup_transform`` against the
   same chain composed with numpy 4x4 matrices and scipy ``Slerp`` (built once per link, the
   baseline's best case). Target <= 15 us median and >= 2x faster than the baseline.
2. Ingest: ``/tf`` messages of 10 transforms each through the memory transport into a
   TransformListener (KEEP_ALL, nothing dropped), against a subscription that only counts the
   same messages' transforms (the transport's floor). Target >= 100,000 transforms/s.
3. A waiting ``lookup_transform`` on the memory transport: from the publish of the message
   that completes the chain to the lookup's return, against a plain subscription's
   publish-to-receive time (the floor). Target: within 1 ms.
4. Transforming a 100,000-point cloud with ``await buffer.transform(points, ...)``, against
   numpy's ``points @ R.T + t`` alone. Target <= 5 ms.

Run: python tests/benchmarks/bench_tf.py [--quick]
"""

from __future__ import annotations

import bisect
import gc
import math
import random
import statistics
import sys
import time
from typing import Any

import anyio
import numpy as np

from aiorobo import Context, Node, QoS, deserialize, serialize
from aiorobo.qos import History
from aiorobo.tf import Buffer, TransformListener, transform_points
from interfaces.builtin_interfaces.msg import Time
from interfaces.geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from interfaces.std_msgs.msg import Header
from interfaces.tf2_msgs.msg import TFMessage

QUICK = "--quick" in sys.argv
NS = 1_000_000_000
LINKS = 5
SAMPLES = 500
QUERIES = 2_000 if QUICK else 10_000
INGEST_MESSAGES = 2_000 if QUICK else 10_000
LATENCY_ROUNDS = 100 if QUICK else 300
CLOUD = 100_000
rng = random.Random(17)


def random_pose() -> tuple[float, ...]:
    q = [rng.gauss(0.0, 1.0) for _ in range(4)]
    n = math.sqrt(sum(v * v for v in q))
    return (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1), *(v / n for v in q))


def median_us(samples: list[int]) -> float:
    return statistics.median(samples) / 1000


# -- 1. lookups ----------------------------------------------------------------------------------


def chain() -> tuple[Buffer, list[tuple[list[int], list[tuple[float, ...]]]], list[int]]:
    buffer = Buffer(cache_time=SAMPLES / 50 + 1)
    links = []
    start = 1_000 * NS
    for k in range(1, LINKS + 1):
        stamps = [start + i * NS // 50 for i in range(SAMPLES)]
        poses = [random_pose() for _ in stamps]
        for stamp, pose in zip(stamps, poses, strict=True):
            buffer.set_pose(f"f{k}", f"f{k - 1}", stamp, pose)  # type: ignore[arg-type]
        links.append((stamps, poses))
    queries = [rng.randrange(start + 1, start + (SAMPLES - 1) * NS // 50) for _ in range(QUERIES)]
    return buffer, links, queries


def numpy_scipy_lookup(links: list[Any]) -> Any:
    """The baseline: per link a scipy Slerp over its whole series (built once) and a linear
    translation, as 4x4 matrices multiplied along the chain."""
    from scipy.spatial.transform import Rotation, Slerp

    prepared = []
    for stamps, poses in links:
        array = np.asarray(poses)
        times = np.asarray(stamps, dtype=np.float64)
        prepared.append((stamps, array[:, :3], Slerp(times, Rotation.from_quat(array[:, 3:]))))

    def lookup(time: int) -> Any:
        result = np.eye(4)
        for stamps, translations, slerp in prepared:
            i = bisect.bisect_left(stamps, time)
            t0, t1 = stamps[i - 1], stamps[i]
            r = (time - t0) / (t1 - t0)
            m = np.eye(4)
            m[:3, :3] = slerp([float(time)]).as_matrix()[0]
            m[:3, 3] = translations[i - 1] + (translations[i] - translations[i - 1]) * r
            result = result @ m
        return result

    return lookup


def timed(fn: Any, queries: list[int]) -> list[int]:
    out = []
    clock = time.perf_counter_ns
    for q in queries:
        t0 = clock()
        fn(q)
        out.append(clock() - t0)
    return out


def bench_lookups() -> None:
    buffer, links, queries = chain()
    baseline = numpy_scipy_lookup(links)
    target, source = "f0", f"f{LINKS}"
    # the same answer both ways (a sanity check, not the test of correctness)
    pose, _ = buffer.lookup_pose(target, source, queries[0])
    assert np.allclose(baseline(queries[0])[:3, 3], pose[:3], atol=1e-9)

    def core(q: int) -> None:
        buffer.lookup_pose(target, source, q)

    stamps = [Time(sec=q // NS, nanosec=q % NS) for q in queries]
    by_query = dict(zip(queries, stamps, strict=True))

    def message(q: int) -> None:
        buffer.lookup_transform_core(target, source, by_query[q])

    async def awaited() -> list[int]:
        out = []
        clock = time.perf_counter_ns
        for stamp in stamps:
            t0 = clock()
            await buffer.lookup_transform(target, source, stamp, 1.0)
            out.append(clock() - t0)
        return out

    gc.collect()
    rounds: dict[str, list[float]] = {"pose": [], "message": [], "await": [], "numpy": []}
    for _ in range(3):  # interleaved, so that a loaded machine hurts all alike
        rounds["pose"].append(median_us(timed(core, queries)))
        rounds["message"].append(median_us(timed(message, queries)))
        rounds["await"].append(median_us(anyio.run(awaited)))
        rounds["numpy"].append(median_us(timed(baseline, queries[: QUERIES // 4])))
    best = {k: min(v) for k, v in rounds.items()}
    print(f"lookup, {LINKS}-link chain, interpolated (median of {QUERIES}, best of 3 rounds):")
    print(f"  lookup_pose (tuples)             {best['pose']:8.2f} us")
    print(f"  lookup_transform_core (message)  {best['message']:8.2f} us")
    print(
        f"  await lookup_transform (message) {best['await']:8.2f} us   target <= 15 us: "
        f"{'met' if best['await'] <= 15 else 'NOT met'}"
    )
    print(f"  baseline numpy 4x4 + scipy Slerp {best['numpy']:8.2f} us")
    print(
        f"  ratio baseline / await lookup_transform: {best['numpy'] / best['await']:.1f}x "
        f"(target >= 2x); baseline / lookup_pose: {best['numpy'] / best['pose']:.1f}x"
    )


# -- 2. ingest -----------------------------------------------------------------------------------


def tf_messages(count: int) -> list[Any]:
    """Decoded (sealed) TFMessages of 10 transforms each, stamps increasing."""
    out = []
    for m in range(count):
        stamp = 1_000 * NS + m * NS // 100
        sec, nanosec = divmod(stamp, NS)
        transforms = [
            TransformStamped(
                header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=f"p{k}"),
                child_frame_id=f"c{k}",
                transform=Transform(translation=Vector3(x=float(m)), rotation=Quaternion()),
            )
            for k in range(10)
        ]
        out.append(deserialize(serialize(TFMessage(transforms=transforms)), TFMessage))
    return out


class CountingBuffer(Buffer):
    """Sets ``done`` once ``total`` transforms were stored."""

    def __init__(self, total: int, done: anyio.Event) -> None:
        super().__init__(cache_time=1000.0)
        self.total = total
        self.done = done

    def set_transforms(self, transforms: Any, authority: str = "", is_static: bool = False) -> int:
        count = super().set_transforms(transforms, authority, is_static)
        if self.stored >= self.total:
            self.done.set()
        return count


def direct_ingest(messages: list[Any]) -> float:
    buffer = Buffer(cache_time=1000.0)
    t0 = time.perf_counter()
    for message in messages:
        buffer.set_transforms(message.transforms, "direct")
    return 10 * len(messages) / (time.perf_counter() - t0)


async def ingest(messages: list[Any], listener: bool) -> float:
    qos = QoS(depth=100, history=History.KEEP_ALL)
    total = 10 * len(messages)
    async with (
        Context("memory") as ctx,
        Node("source", context=ctx, parameter_services=False) as source,
        Node("sink", context=ctx, parameter_services=False) as sink,
    ):
        pub = source.create_publisher(TFMessage, "/tf", qos)
        done = anyio.Event()
        buffer = CountingBuffer(total, done)
        if listener:
            TransformListener(sink, buffer, qos=qos)
        else:
            sub = sink.create_subscription(TFMessage, "/tf", qos)
        await pub.wait_for_subscribers(1, timeout=5)
        counted = 0

        async def count() -> None:
            nonlocal counted
            async for message in sub:
                counted += len(message.transforms)
                if counted >= total:
                    done.set()
                    return

        async with anyio.create_task_group() as tg:
            if not listener:
                tg.start_soon(count)
            t0 = time.perf_counter()
            for message in messages:
                await pub.publish(message)
            await done.wait()
            elapsed = time.perf_counter() - t0
        return total / elapsed


def bench_ingest() -> None:
    messages = tf_messages(INGEST_MESSAGES)
    ours, floor, direct = [], [], []
    for _ in range(3):
        ours.append(anyio.run(ingest, messages, True))
        floor.append(anyio.run(ingest, messages, False))
        direct.append(direct_ingest(messages))
    print(
        f"ingest, /tf messages of 10 transforms, memory transport ({10 * len(messages)} "
        "transforms, best of 3):"
    )
    print(
        f"  TransformListener into a Buffer  {max(ours):>10,.0f} transforms/s   target >= "
        f"100,000: {'met' if max(ours) >= 100_000 else 'NOT met'}"
    )
    print(
        f"  baseline: a subscription counting them {max(floor):>10,.0f} transforms/s "
        f"(ratio {max(ours) / max(floor):.2f})"
    )
    print(
        f"  Buffer.set_transforms alone, no transport {max(direct):>10,.0f} transforms/s "
        f"(ratio {max(ours) / max(direct):.2f})"
    )


# -- 3. waiting-lookup latency ------------------------------------------------------------------


async def latency() -> tuple[list[int], list[int]]:
    async with (
        Context("memory") as ctx,
        Node("robot", context=ctx, parameter_services=False) as robot,
        Node("consumer", context=ctx, parameter_services=False) as consumer,
    ):
        buffer = Buffer()
        TransformListener(consumer, buffer)
        pub = robot.create_publisher(TFMessage, "/tf", QoS(depth=100))
        plain = consumer.create_subscription(TFMessage, "/plain", QoS(depth=100))
        plain_pub = robot.create_publisher(TFMessage, "/plain", QoS(depth=100))
        await pub.wait_for_subscribers(1, timeout=5)
        await plain_pub.wait_for_subscribers(1, timeout=5)
        static = TFMessage(
            transforms=[
                TransformStamped(
                    header=Header(frame_id="base_link"),
                    child_frame_id="laser",
                    transform=Transform(rotation=Quaternion()),
                )
            ]
        )
        buffer.set_transforms(static.transforms, is_static=True)
        waits, floors = [], []
        clock = time.perf_counter_ns
        for k in range(LATENCY_ROUNDS):
            stamp = Time(sec=1_000 + k)
            message = deserialize(
                serialize(
                    TFMessage(
                        transforms=[
                            TransformStamped(
                                header=Header(stamp=stamp, frame_id="odom"),
                                child_frame_id="base_link",
                                transform=Transform(
                                    translation=Vector3(x=k), rotation=Quaternion()
                                ),
                            )
                        ]
                    )
                ),
                TFMessage,
            )
            returned = 0
            waiting = anyio.Event()

            async def wait(stamp: Time, waiting: anyio.Event) -> None:
                nonlocal returned
                waiting.set()
                await buffer.lookup_transform("odom", "laser", stamp, 5.0)
                returned = clock()

            async with anyio.create_task_group() as tg:
                tg.start_soon(wait, stamp, waiting)
                await waiting.wait()
                await anyio.sleep(0)  # the lookup is parked on the buffer's event
                t0 = clock()
                await pub.publish(message)
            waits.append(returned - t0)
            t0 = clock()
            await plain_pub.publish(message)
            await plain.receive()
            floors.append(clock() - t0)
        return waits, floors


def bench_latency() -> None:
    waits, floors = anyio.run(latency)
    waits.sort()
    p99 = waits[int(len(waits) * 0.99) - 1] / 1000
    print(f"waiting lookup_transform, memory transport ({LATENCY_ROUNDS} rounds):")
    print(
        f"  publish of the completing message -> lookup returns: median "
        f"{median_us(waits):.1f} us, p99 {p99:.1f} us   target <= 1000 us: "
        f"{'met' if median_us(waits) <= 1000 else 'NOT met'}"
    )
    print(
        f"  baseline: publish -> plain subscription receive: median {median_us(floors):.1f} us "
        f"(ratio {median_us(waits) / median_us(floors):.2f})"
    )


# -- 4. point clouds ------------------------------------------------------------------------------


def bench_cloud() -> None:
    from scipy.spatial.transform import Rotation

    buffer = Buffer()
    pose = random_pose()
    buffer.set_pose("laser", "odom", 1_000 * NS, pose)  # type: ignore[arg-type]
    points = np.random.default_rng(1).uniform(-10, 10, (CLOUD, 3))
    stamp = Time(sec=1_000)

    async def ours() -> list[int]:
        out = []
        for _ in range(20):
            t0 = time.perf_counter_ns()
            await buffer.transform(points, "odom", frame="laser", stamp=stamp)
            out.append(time.perf_counter_ns() - t0)
        return out

    rotation = Rotation.from_quat(pose[3:]).as_matrix()
    translation = np.asarray(pose[:3])

    def floor() -> list[int]:
        out = []
        for _ in range(20):
            t0 = time.perf_counter_ns()
            _ = points @ rotation.T + translation
            out.append(time.perf_counter_ns() - t0)
        return out

    assert np.allclose(transform_points(pose, points), points @ rotation.T + translation)  # type: ignore[arg-type]
    mine = min(median_us(anyio.run(ours)) for _ in range(3)) / 1000
    base = min(median_us(floor()) for _ in range(3)) / 1000
    print(f"transform a {CLOUD:,}-point cloud (median of 20, best of 3):")
    print(
        f"  await buffer.transform(points, ...) {mine:.2f} ms   target <= 5 ms: "
        f"{'met' if mine <= 5 else 'NOT met'}"
    )
    print(f"  baseline numpy points @ R.T + t     {base:.2f} ms (ratio {mine / base:.2f})")


if __name__ == "__main__":
    bench_lookups()
    bench_ingest()
    bench_latency()
    bench_cloud()
