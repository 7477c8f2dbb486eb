"""Topics, QoS and raw subscriptions: the same behaviour on every transport."""

from __future__ import annotations

import anyio
import pytest
from conftest import Pair

from aiorobo import Durability, History, Node, QoS, Reliability, serialize
from aiorobo.transport._base import IncompatibleQoS, Matched
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio
WAIT = 5.0


async def test_messages_arrive_in_order_with_info(pair: Pair) -> None:
    async with (
        pair() as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(String, "chatter", qos=10)
        sub = listener.create_subscription(String, "chatter", qos=10)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        assert await sub.wait_for_publishers(1, timeout=WAIT)
        for n in range(5):
            await pub.publish(String(data=f"hello {n}"))
        got = []
        with anyio.fail_after(WAIT):
            async for msg, info in sub.with_info():
                got.append((msg.data, info.sequence_number))
                if len(got) == 5:
                    break
        assert got == [(f"hello {n}", n + 1) for n in range(5)]
        assert info.publisher_gid == listener.graph.publishers("chatter")[0].gid
        assert info.publisher_gid == pub.gid == pub.info.gid
        assert listener.graph.subscriptions("chatter")[0].gid == sub.gid
        assert sub.statistics().received == 5


async def test_incompatible_qos_is_reported_and_nothing_is_delivered(pair: Pair) -> None:
    async with (
        pair() as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        best_effort = QoS(depth=5, reliability=Reliability.BEST_EFFORT)
        pub = talker.create_publisher(String, "lossy", qos=best_effort)
        sub = listener.create_subscription(String, "lossy", qos=QoS(depth=5))
        with anyio.fail_after(WAIT):
            async for event in sub.events():
                if isinstance(event, IncompatibleQoS):
                    break
        assert event.policy.name == "RELIABILITY"
        with anyio.fail_after(WAIT):
            async for event in pub.events():
                if isinstance(event, IncompatibleQoS):
                    break
        await pub.publish(String(data="x"))
        await anyio.sleep(0.3)
        assert sub.statistics().received == 0
        assert sub.publisher_count == 0 and pub.subscription_count == 0


async def test_keep_last_keeps_the_newest_and_counts_drops(pair: Pair) -> None:
    async with (
        pair() as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(String, "burst", qos=20)
        sub = listener.create_subscription(String, "burst", qos=2)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        for n in range(10):
            await pub.publish(String(data=str(n)))
        with anyio.fail_after(WAIT):
            while sub.statistics().received + sub.statistics().dropped < 10:
                await anyio.sleep(0.02)
        got = [sub.receive_nowait().data for _ in range(sub.statistics().queued)]
        assert got == ["8", "9"]
        assert sub.statistics().dropped == 8


async def test_keep_all_loses_nothing_under_backpressure(pair: Pair) -> None:
    qos = QoS(depth=3, history=History.KEEP_ALL)
    async with (
        pair() as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(String, "all", qos=qos)
        sub = listener.create_subscription(String, "all", qos=qos)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        got: list[str] = []

        async def read() -> None:
            async for msg in sub:
                got.append(msg.data)
                await anyio.sleep(0.002)
                if len(got) == 30:
                    return

        with anyio.fail_after(WAIT * 2):
            async with anyio.create_task_group() as tg:
                tg.start_soon(read)
                for n in range(30):
                    await pub.publish(String(data=str(n)))
        assert got == [str(n) for n in range(30)]
        assert sub.statistics().dropped == 0


async def test_transient_local_reaches_a_late_subscriber(pair: Pair) -> None:
    latched = QoS(depth=3, durability=Durability.TRANSIENT_LOCAL)
    async with pair() as (a, b), Node("talker", context=a) as talker:
        pub = talker.create_publisher(String, "latched", qos=latched)
        for n in range(5):
            await pub.publish(String(data=str(n)))
        async with Node("late", context=b) as late:
            sub = late.create_subscription(String, "latched", qos=latched)
            with anyio.fail_after(WAIT):
                got = [(await sub.receive()).data for _ in range(3)]
            assert got == ["2", "3", "4"]


async def test_raw_subscription_gets_the_cdr_bytes(pair: Pair) -> None:
    async with (
        pair() as (a, b),
        Node("talker", context=a) as talker,
        Node("recorder", context=b) as recorder,
    ):
        # (subscription first: GenericSubscription cannot take a match during __init__)
        sub = recorder.create_generic_subscription("raw")
        pub = talker.create_publisher(String, "raw", qos=10)
        assert await sub.wait_for_publishers(1, timeout=WAIT)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        msg = String(data="bytes please")
        await pub.publish(msg)
        with anyio.fail_after(WAIT):
            raw = await sub.receive()
        assert raw.data == serialize(msg)
        assert raw.type_name == "std_msgs/msg/String"


async def test_matched_events_follow_a_subscription_closing(pair: Pair) -> None:
    async with (
        pair() as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(String, "come_and_go", qos=10)
        sub = listener.create_subscription(String, "come_and_go", qos=10)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        sub.close()
        with anyio.fail_after(WAIT):
            async for event in pub.events():
                if isinstance(event, Matched) and event.change < 0:
                    break
        assert event.current_count == 0 and pub.subscription_count == 0
