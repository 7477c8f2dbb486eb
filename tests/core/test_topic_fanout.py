"""The in-process fast paths: one peer filled inline, fan-out to several, counters derived
on the consumer side, readers woken by a waiting producer's slow path."""

from __future__ import annotations

import anyio
import pytest

from aiorobo import Node, QoS
from aiorobo._channel import Channel
from tests.core._msgs import Count

pytestmark = pytest.mark.anyio


async def test_fan_out_counts_each_subscription_exactly() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Count, "c")
        subs = [node.create_subscription(Count, "c", qos=QoS(depth=d)) for d in (1, 3, 50)]
        msgs = [Count(n=i) for i in range(20)]
        for msg in msgs:
            await pub.publish(msg)
        for sub, depth in zip(subs, (1, 3, 50), strict=True):
            kept = min(depth, 20)
            stats = sub.statistics()
            assert (stats.received, stats.dropped, stats.queued) == (20, 20 - kept, kept)
            got = [sub.receive_nowait() for _ in range(kept)]
            assert got == msgs[20 - kept :]
            assert all(a is b for a, b in zip(got, msgs[20 - kept :], strict=True))  # zero copy
            assert sub.statistics().taken == kept and sub.statistics().received == 20


async def test_fan_out_follows_subscriptions_coming_and_going() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Count, "c")
        first = node.create_subscription(Count, "c", qos=100)
        await pub.publish(Count(n=0))  # one peer: filled inline
        second = node.create_subscription(Count, "c", qos=100)
        await pub.publish(Count(n=1))  # two peers
        first.close()
        await pub.publish(Count(n=2))  # one peer again, the other one closed
        third = node.create_subscription(Count, "c", qos=100)
        await pub.publish(Count(n=3))
        second.close()
        third.close()
        await pub.publish(Count(n=4))  # nobody listens
        assert pub.subscription_count == 0
        # a closed subscription keeps what it had queued, and nothing after
        got = [[sample[0].n for sample in s._channel.drain()] for s in (first, second, third)]
        assert got == [[0, 1], [1, 2, 3], [3]]
        assert [s.statistics().received for s in (first, second, third)] == [2, 3, 1]


async def test_waiting_readers_are_woken_on_every_path() -> None:
    """Readers wait on one subscription, on several, and behind a KEEP_ALL peer."""
    async with Node("n") as node:
        pub = node.create_publisher(Count, "c")
        lone = node.create_subscription(Count, "c", qos=QoS(depth=2, history="keep_all"))  # type: ignore[arg-type]
        got: dict[str, list[int]] = {"lone": [], "a": [], "b": []}

        async def read(name: str, sub: object, n: int) -> None:
            async for msg in sub:  # type: ignore[attr-defined]
                got[name].append(msg.n)
                if len(got[name]) == n:
                    return

        with anyio.fail_after(5):
            async with anyio.create_task_group() as tg:
                tg.start_soon(read, "lone", lone, 10)
                await anyio.wait_all_tasks_blocked()  # the reader waits on an empty queue
                for i in range(10):
                    await pub.publish(Count(n=i))
            lone.close()
            a = node.create_subscription(Count, "c", qos=10)
            b = node.create_subscription(Count, "c", qos=10)
            async with anyio.create_task_group() as tg:
                tg.start_soon(read, "a", a, 5)
                tg.start_soon(read, "b", b, 5)
                for i in range(5):
                    await anyio.wait_all_tasks_blocked()  # both readers wait for each message
                    await pub.publish(Count(n=i))
        assert got == {"lone": list(range(10)), "a": list(range(5)), "b": list(range(5))}


async def test_keep_all_and_keep_last_peers_together() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Count, "c")
        slow = node.create_subscription(Count, "c", qos=QoS(depth=3, history="keep_all"))  # type: ignore[arg-type]
        lossy = node.create_subscription(Count, "c", qos=2)
        received: list[int] = []

        async def reader() -> None:
            async for msg in slow:
                received.append(msg.n)
                await anyio.sleep(0.001)
                if len(received) == 30:
                    return

        with anyio.fail_after(5):
            async with anyio.create_task_group() as tg:
                tg.start_soon(reader)
                for i in range(30):
                    await pub.publish(Count(n=i))
        assert received == list(range(30))
        assert slow.statistics().dropped == 0
        stats = lossy.statistics()
        assert stats.received == 30 and stats.dropped == 28 and stats.queued == 2


def test_channel_counters_are_derived_on_the_consumer_side() -> None:
    channel: Channel[int] = Channel(3)
    assert channel.last is None and channel.received == 0
    for i in range(5):
        channel.push(i)
    assert (channel.received, channel.evicted, channel.taken, channel.last) == (5, 2, 0, 4)  # type: ignore[comparison-overlap]
    assert channel.get_nowait() == 2
    assert channel.drain() == [3, 4]
    assert (channel.received, channel.taken, len(channel), channel.last) == (5, 3, 0, 4)  # type: ignore[comparison-overlap]
    channel.close()
    channel.push(9)  # discarded, not counted
    assert (channel.received, channel.last) == (5, 4)  # type: ignore[comparison-overlap]


async def test_a_cancelled_reader_does_not_stall_producers() -> None:
    channel: Channel[int] = Channel(2)
    with anyio.move_on_after(0.01):
        await channel.get()  # leaves its wake-up behind
    channel.push(1)
    channel.push(2)
    channel.push(3)
    assert (channel.received, channel.evicted) == (3, 1)
    assert [await channel.get(), await channel.get()] == [2, 3]
