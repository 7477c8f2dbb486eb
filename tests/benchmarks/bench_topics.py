"""Topic throughput on the memory transport against asyncio.Queue and an anyio stream.

1 publisher -> 1 subscriber, KEEP_ALL depth 100 (nothing dropped), 200,000 pre-built small
messages, counting received messages, best of 5, on asyncio; all baselines carry the same
objects in the same run. Also 1 -> 10 subscribers (cost per message relative to 1 -> 1), and
memory growth of a KEEP_LAST(10) subscriber that never reads under 1,000,000 publishes.

Run: python tests/benchmarks/bench_topics.py [--quick]
"""

from __future__ import annotations

import asyncio
import gc
import resource
import sys
import time
from collections.abc import Awaitable, Callable

import anyio

from aiorobo import Context, Node, QoS
from aiorobo.qos import History

N = 200_000
REPEATS = 5
QUICK = "--quick" in sys.argv
if QUICK:
    N, REPEATS = 50_000, 3


def _messages() -> list[object]:
    from interfaces.std_msgs.msg import String

    return [String(data=f"m{i}") for i in range(N)]


async def bench_asyncio_queue(items: list[object]) -> float:
    queue: asyncio.Queue[object] = asyncio.Queue(maxsize=100)

    async def consume() -> None:
        for _ in range(len(items)):
            await queue.get()

    start = time.perf_counter()
    consumer = asyncio.create_task(consume())
    for item in items:
        await queue.put(item)
    await consumer
    return time.perf_counter() - start


async def bench_anyio_stream(items: list[object]) -> float:
    send, receive = anyio.create_memory_object_stream[object](100)

    async def consume() -> None:
        for _ in range(len(items)):
            await receive.receive()

    start = time.perf_counter()
    async with anyio.create_task_group() as tg:
        tg.start_soon(consume)
        for item in items:
            await send.send(item)
    return time.perf_counter() - start


async def bench_aiorobo(items: list[object], subscribers: int = 1) -> float:
    from interfaces.std_msgs.msg import String

    qos = QoS(depth=100, history=History.KEEP_ALL)
    async with Context("memory") as ctx, Node("bench", context=ctx) as node:
        pub = node.create_publisher(String, "bench", qos=qos)
        subs = [node.create_subscription(String, "bench", qos=qos) for _ in range(subscribers)]
        counts = [0] * subscribers

        async def consume(index: int) -> None:
            sub = subs[index]
            n = 0
            async for _ in sub:
                n += 1
                if n == len(items):
                    break
            counts[index] = n

        start = time.perf_counter()
        async with anyio.create_task_group() as tg:
            for i in range(subscribers):
                tg.start_soon(consume, i)
            for item in items:
                await pub.publish(item)  # type: ignore[arg-type]
        elapsed = time.perf_counter() - start
        assert counts == [len(items)] * subscribers, counts
        assert all(s.statistics().dropped == 0 for s in subs)
    return elapsed


async def bench_fanout(items: list[object], subscribers: int) -> float:
    """Publisher-side cost only: KEEP_LAST(10) subscribers that do not read while we publish."""
    from interfaces.std_msgs.msg import String

    async with Context("memory") as ctx, Node("fanout", context=ctx) as node:
        pub = node.create_publisher(String, "fanout")
        subs = [node.create_subscription(String, "fanout", qos=10) for _ in range(subscribers)]
        start = time.perf_counter()
        for item in items:
            await pub.publish(item)  # type: ignore[arg-type]
        elapsed = time.perf_counter() - start
        assert all(s.statistics().received == len(items) for s in subs)
    return elapsed


async def bench_slow_reader(items: list[object], with_reader: bool) -> float:
    """A KEEP_LAST(10) publisher at full speed, with or without a reader that sleeps 1 ms per
    message: the publisher's time should not change."""
    from interfaces.std_msgs.msg import String

    async with Context("memory") as ctx, Node("slow", context=ctx) as node:
        pub = node.create_publisher(String, "slow")
        sub = node.create_subscription(String, "slow", qos=10)

        async def read_slowly() -> None:
            async for _ in sub:
                await anyio.sleep(0.001)

        async with anyio.create_task_group() as tg:
            if with_reader:
                tg.start_soon(read_slowly)
            await anyio.sleep(0)
            start = time.perf_counter()
            for item in items:
                await pub.publish(item)  # type: ignore[arg-type]
            elapsed = time.perf_counter() - start
            tg.cancel_scope.cancel()
    return elapsed


def best_of(fn: Callable[[], Awaitable[float]]) -> float:
    times = []  # type: ignore[var-annotated]
    for _ in range(REPEATS):
        gc.collect()
        times.append(asyncio.run(fn()))  # type: ignore[arg-type]
    return min(times)  # type: ignore[no-any-return]


def rss_kib() -> int:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


async def memory_check(publishes: int) -> tuple[float, int, int]:
    from interfaces.std_msgs.msg import String

    async with Context("memory") as ctx, Node("mem", context=ctx) as node:
        pub = node.create_publisher(String, "mem")
        sub = node.create_subscription(String, "mem", qos=10)
        msg = String(data="x" * 16)
        for _ in range(1000):
            await pub.publish(String(data="warm"))
        before = rss_kib()
        for _ in range(publishes):
            await pub.publish(msg)
        grown = (rss_kib() - before) / 1024
        stats = sub.statistics()
        return grown, stats.received, stats.dropped


def main() -> None:
    items = _messages()
    for m in items:
        m._seal()  # type: ignore[attr-defined]
    queue_t = best_of(lambda: bench_asyncio_queue(items))
    stream_t = best_of(lambda: bench_anyio_stream(items))
    robo_t = best_of(lambda: bench_aiorobo(items))
    robo10_t = best_of(lambda: bench_aiorobo(items, subscribers=10))
    fan1_t = best_of(lambda: bench_fanout(items, 1))
    fan10_t = best_of(lambda: bench_fanout(items, 10))
    alone_t = best_of(lambda: bench_slow_reader(items, False))
    slow_t = best_of(lambda: bench_slow_reader(items, True))
    rate = lambda t: N / t / 1e3  # noqa: E731
    print(f"messages: {N}, best of {REPEATS}, asyncio backend")
    print(f"asyncio.Queue(100)      {rate(queue_t):8.0f} k msg/s")
    print(f"anyio stream(100)       {rate(stream_t):8.0f} k msg/s")
    print(f"aiorobo 1->1 KEEP_ALL   {rate(robo_t):8.0f} k msg/s")
    print(f"aiorobo 1->10 KEEP_ALL  {rate(robo10_t):8.0f} k msg/s (per publish)")
    print(f"ratio aiorobo / asyncio.Queue  = {queue_t / robo_t:.2f}  (target >= 1.0)")
    print(f"ratio aiorobo / anyio stream   = {stream_t / robo_t:.2f}  (target >= 5.0)")
    print(f"cost 1->10 / 1->1 per published message, receivers included = {robo10_t / robo_t:.2f}")
    print(
        f"cost 1->10 / 1->1 per delivered message                     = "
        f"{robo10_t / 10 / robo_t:.2f}"
    )
    print(
        f"publisher-side fan-out cost 1->10 / 1->1 (readers idle)        = "
        f"{fan10_t / fan1_t:.2f}  (target < 3.0)"
    )
    print(
        f"KEEP_LAST publisher with a 1 ms/message reader: rate {alone_t / slow_t:.2f}x of its "
        "rate with an idle subscription (target >= 0.90)"
    )
    publishes = 200_000 if QUICK else 1_000_000
    grown, received, dropped = asyncio.run(memory_check(publishes))
    print(
        f"KEEP_LAST(10) never read, {publishes} publishes: RSS +{grown:.2f} MB, "
        f"received {received}, dropped {dropped} (exact: {dropped == received - 10})"
    )


if __name__ == "__main__":
    main()
