"""Topics on the memory transport: delivery, QoS, sealing, statistics, info, events."""

from __future__ import annotations

import anyio
import pytest

from aiorobo import (
    Context,
    Durability,
    IncompatibleQoS,
    IncompatibleType,
    Matched,
    Node,
    Policy,
    QoS,
    Reliability,
    SealedMessageError,
    WouldBlock,
)
from aiorobo.testing import VirtualClock, wait_until
from aiorobo.transport import DDS_RULES
from aiorobo.transport.memory import MemoryTransport
from tests.core._msgs import Count, Text

pytestmark = pytest.mark.anyio


async def test_imperative_publish_receive() -> None:
    async with Node("talker") as node:
        pub = node.create_publisher(Text, "chatter", qos=10)
        async with node.create_subscription(Text, "chatter") as sub:
            await pub.publish(Text(data="hi"))
            msg = await sub.receive()
    assert msg.data == "hi"
    assert pub.topic == "/chatter"


async def test_zero_copy_and_sealing() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Text, "t")
        sub_a = node.create_subscription(Text, "t")
        sub_b = node.create_subscription(Text, "t")
        original = Text(data="x")
        await pub.publish(original)
        a, b = await sub_a.receive(), await sub_b.receive()
        assert a is original and b is original
        with pytest.raises(SealedMessageError, match="model_copy"):
            a.data = "changed"
        copy = a.model_copy()
        copy.data = "changed"
        assert copy.data == "changed" and original.data == "x"


async def test_declarative_endpoints_match_before_handlers_run() -> None:
    node = Node("talker", namespace="/robot1")
    got: list[str] = []
    done = anyio.Event()

    @node.publisher(Text, "chatter", qos=10)
    async def chatter():  # type: ignore[no-untyped-def]
        for n in range(3):
            yield Text(data=f"Hello {n}")

    @node.subscription(Text, "chatter")
    async def listen(messages):  # type: ignore[no-untyped-def]
        async for msg in messages:
            got.append(msg.data)
            if len(got) == 3:
                done.set()

    async with node:
        with anyio.fail_after(2):
            await done.wait()
    assert got == ["Hello 0", "Hello 1", "Hello 2"]
    assert chatter.__name__ == "chatter"  # decorators return the function


async def test_keep_last_drops_counted_exactly() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Count, "c")
        sub = node.create_subscription(Count, "c", qos=QoS(depth=5))
        for i in range(1000):
            await pub.publish(Count(n=i))
        stats = sub.statistics()
        assert stats.received == 1000 and stats.dropped == 995 and stats.queued == 5
        assert [sub.receive_nowait().n for _ in range(5)] == [995, 996, 997, 998, 999]
        with pytest.raises(WouldBlock):
            sub.receive_nowait()


async def test_keep_all_backpressure_reaches_publisher() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Count, "c")
        sub = node.create_subscription(Count, "c", qos=QoS(depth=4, history="keep_all"))  # type: ignore[arg-type]
        for i in range(4):
            pub.publish_nowait(Count(n=i))
        with pytest.raises(WouldBlock):
            pub.publish_nowait(Count(n=99))
        published = []

        async def producer() -> None:
            for i in range(4, 10):
                await pub.publish(Count(n=i))
                published.append(i)

        async with anyio.create_task_group() as tg:
            tg.start_soon(producer)
            await anyio.wait_all_tasks_blocked()
            assert published == []  # blocked: the queue is full
            received = [(await sub.receive()).n for _ in range(10)]
        assert received == list(range(10))
        assert sub.statistics().dropped == 0


async def test_publish_wrong_type_rejected() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Text, "t")
        with pytest.raises(TypeError, match="aiorobo_test/msg/Text"):
            await pub.publish(Count(n=1))  # type: ignore[arg-type]


async def test_best_effort_publisher_reaches_reliable_subscription_on_memory() -> None:
    # rmw_zenoh's rule, which the memory transport follows: QoS never refuses a peer
    async with Node("n") as node:
        pub = node.create_publisher(Text, "t", qos=QoS.sensor_data())
        sub = node.create_subscription(Text, "t", qos=QoS(reliability=Reliability.RELIABLE))
        assert pub.subscription_count == 1 and sub.publisher_count == 1
        await pub.publish(Text(data="delivered"))
        assert sub.receive_nowait().data == "delivered"
        assert not pub.incompatible and not sub.incompatible


class _DdsRulesMemory(MemoryTransport):
    """The memory transport with DDS's matching rules (what a DDS transport selects)."""

    rules = DDS_RULES


async def test_dds_rules_refuse_incompatible_qos_and_both_sides_hear() -> None:
    async with (
        Context(transport=_DdsRulesMemory()) as ctx,
        Node("n", context=ctx) as node,
    ):
        pub = node.create_publisher(Text, "t", qos=QoS.sensor_data())
        sub = node.create_subscription(Text, "t", qos=QoS(reliability=Reliability.RELIABLE))
        assert pub.subscription_count == 0 and sub.publisher_count == 0
        pub_events = pub.events()
        sub_events = sub.events()
        e1 = await anext(pub_events)
        e2 = await anext(sub_events)
        assert isinstance(e1, IncompatibleQoS) and e1.policy is Policy.RELIABILITY
        assert isinstance(e2, IncompatibleQoS) and e2.policy is Policy.RELIABILITY
        await pub.publish(Text(data="lost"))
        assert sub.statistics().received == 0


async def test_type_mismatch_does_not_connect() -> None:
    async with Node("n") as node:
        node.create_publisher(Text, "t")
        sub = node.create_subscription(Count, "t")
        event = await anext(sub.events())
        assert isinstance(event, IncompatibleType)
        assert event.remote.type_name == "aiorobo_test/msg/Text"


async def test_matched_events_and_wait_for_subscribers() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Text, "t")
        assert not await pub.wait_for_subscribers(timeout=0.01)
        sub = node.create_subscription(Text, "t")
        assert await pub.wait_for_subscribers(timeout=1)
        event = await anext(pub.events())
        assert isinstance(event, Matched) and event.current_count == 1
        sub.close()
        assert pub.subscription_count == 0


async def test_transient_local_late_joiner_gets_last_depth() -> None:
    latched = QoS(depth=3, durability=Durability.TRANSIENT_LOCAL)
    async with Node("n") as node:
        pub = node.create_publisher(Count, "map", qos=latched)
        for i in range(5):
            await pub.publish(Count(n=i))
        late = node.create_subscription(Count, "map", qos=latched)
        volatile = node.create_subscription(Count, "map")
        assert [late.receive_nowait().n for _ in range(3)] == [2, 3, 4]
        assert volatile.statistics().queued == 0


async def test_with_info_gives_sequence_and_gid() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Text, "t")
        sub = node.create_subscription(Text, "t")
        for i in range(3):
            await pub.publish(Text(data=str(i)))
        seen = []
        async for msg, info in sub.with_info():
            seen.append((msg.data, info.sequence_number, info.publisher_gid))
            if len(seen) == 3:
                break
    assert [s[1] for s in seen] == [1, 2, 3]
    assert all(s[2] == pub.gid and len(s[2]) == 16 for s in seen)


async def test_lifespan_expired_messages_never_delivered() -> None:
    clock = VirtualClock()
    async with Context(clock=clock) as ctx, Node("n", context=ctx) as node:
        pub = node.create_publisher(Text, "t", qos=QoS(lifespan=1.0))
        sub = node.create_subscription(Text, "t")
        await pub.publish(Text(data="old"))
        await clock.advance(1.5)
        await pub.publish(Text(data="fresh"))
        assert (await sub.receive()).data == "fresh"
        assert sub.statistics().expired == 1


async def test_deadline_missed_events_on_virtual_clock() -> None:
    clock = VirtualClock()
    async with Context(clock=clock) as ctx, Node("n", context=ctx) as node:
        pub = node.create_publisher(Text, "t", qos=QoS(deadline=1.0))
        sub = node.create_subscription(Text, "t", qos=QoS(deadline=1.0))
        await pub.publish(Text(data="a"))
        await clock.advance(0.5)
        await pub.publish(Text(data="b"))
        await clock.advance(3.2)
        stats = sub.statistics()
        assert stats.deadline_missed == 3  # periods ending at 2, 3 and 4 s had no message
        assert pub.deadline_missed >= 2


async def test_closed_subscription_ends_iteration() -> None:
    async with Node("n") as node:
        sub = node.create_subscription(Text, "t")
        got: list[str] = []

        async def reader() -> None:
            async for msg in sub:
                got.append(msg.data)

        async with anyio.create_task_group() as tg:
            tg.start_soon(reader)
            pub = node.create_publisher(Text, "t")
            await pub.publish(Text(data="one"))
            await wait_until(lambda: got == ["one"])
            sub.close()
    assert got == ["one"]


async def test_publisher_never_starves_other_tasks() -> None:
    async with Node("n") as node:
        pub = node.create_publisher(Count, "c")
        node.create_subscription(Count, "c", qos=1)
        ticks = 0

        async def other() -> None:
            nonlocal ticks
            while True:
                ticks += 1
                await anyio.sleep(0)

        async with anyio.create_task_group() as tg:
            tg.start_soon(other)
            await anyio.sleep(0)
            start = ticks
            msg = Count(n=1)
            for _ in range(5000):
                await pub.publish(msg)
            assert ticks - start >= 10
            tg.cancel_scope.cancel()


async def test_manual_liveliness_lost_and_regained() -> None:
    from aiorobo import Liveliness, LivelinessChanged, LivelinessLost

    manual = QoS(liveliness=Liveliness.MANUAL_BY_TOPIC, liveliness_lease_duration=1.0)
    clock = VirtualClock()
    async with Context(clock=clock) as ctx, Node("n", context=ctx) as node:
        pub = node.create_publisher(Text, "t", qos=manual)
        sub = node.create_subscription(Text, "t", qos=manual)
        sub_events = sub.events()
        changed = [e for e in [await anext(sub_events), await anext(sub_events)]]
        assert isinstance(changed[1], LivelinessChanged) and changed[1].alive_count == 1
        await pub.publish(Text(data="a"))
        await clock.advance(1.5)
        lost = [e for e in [await anext(pub.events()) for _ in range(2)]]
        assert any(isinstance(e, LivelinessLost) for e in lost)
        event = await anext(sub_events)
        assert isinstance(event, LivelinessChanged)
        assert (event.alive_count, event.not_alive_count) == (0, 1)
        assert event.alive_count_change == -1 and event.not_alive_count_change == 1
        await pub.publish(Text(data="b"))
        event = await anext(sub_events)
        assert isinstance(event, LivelinessChanged)
        assert (event.alive_count, event.not_alive_count) == (1, 0)
        assert (await sub.receive()).data == "a"


async def test_publisher_going_away_changes_liveliness() -> None:
    from aiorobo import LivelinessChanged

    async with Node("n") as node:
        sub = node.create_subscription(Text, "t")
        pub = node.create_publisher(Text, "t")
        pub.close()
        events = [await anext(sub.events()) for _ in range(4)]
        changes = [e for e in events if isinstance(e, LivelinessChanged)]
        assert [(c.alive_count, c.alive_count_change) for c in changes] == [(1, 1), (0, -1)]
