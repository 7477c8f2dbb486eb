"""The transport conformance suite: what every aiorobo transport must do, the same way.

Each check is an ``async def check_...(pair)`` that raises ``AssertionError`` when the
transport misbehaves. ``pair`` is a :data:`ContextPair`: called with no argument, it returns an
async context manager yielding two :class:`~aiorobo.Context` s that reach each other on the
transport under test (on an in-process transport the same context twice is fine; on a network
transport, two sessions, so that every message crosses the wire).

aiorobo runs this suite on each of its transports (``tests/conformance``). A third-party
transport runs it the way trio's stream checks (``trio.testing.check_two_way_stream``) are run:
from its own test suite, with its own pair factory::

    import contextlib

    import pytest

    from aiorobo import Context
    from aiorobo.testing.transport_conformance import CHECKS

    @contextlib.asynccontextmanager
    async def my_pair():
        async with Context(MyTransport()) as a, Context(MyTransport()) as b:
            yield a, b

    @pytest.mark.anyio
    @pytest.mark.parametrize("check", CHECKS, ids=lambda check: check.__name__)
    async def test_my_transport_conforms(check):
        await check(my_pair)

or all checks in one test: ``await check_transport(my_pair)``. :func:`memory_pair` and
:func:`zenoh_pair` are the pair factories of aiorobo's own transports.
"""

from __future__ import annotations

import contextlib
from collections.abc import AsyncIterable, AsyncIterator, Awaitable, Callable, Iterator
from contextlib import AbstractAsyncContextManager
from typing import Generic, TypeVar

import anyio

from aiorobo import (
    Context,
    Durability,
    History,
    IncompatibleQoS,
    Matched,
    Message,
    Node,
    Publisher,
    QoS,
    Reliability,
    ServiceError,
    ServiceUnavailable,
    Subscription,
    WouldBlock,
    serialize,
)
from aiorobo.graph import GraphEventKind
from aiorobo.testing._waiting import wait_until
from aiorobo.testing.zenoh_router import zenoh_options
from interfaces.action_tutorials_interfaces.action import Fibonacci, Fibonacci_Goal
from interfaces.example_interfaces.srv import AddTwoInts, AddTwoInts_Request, AddTwoInts_Response
from interfaces.std_msgs.msg import String

__all__ = [
    "CHECKS",
    "WAIT",
    "Check",
    "ContextPair",
    "check_a_server_closing_fails_the_pending_call",
    "check_action_goal_with_feedback_and_result",
    "check_graph_sees_remote_nodes_endpoints_and_their_departure",
    "check_incompatible_qos_is_reported_and_nothing_is_delivered",
    "check_keep_all_delivers_what_a_closing_publisher_accepted",
    "check_keep_all_loses_nothing_under_backpressure",
    "check_keep_last_counts_every_message_it_loses",
    "check_keep_last_keeps_the_newest_and_counts_drops",
    "check_matched_events_follow_a_subscription_closing",
    "check_messages_arrive_in_order_with_info",
    "check_no_server_means_service_unavailable",
    "check_qos_matching_follows_the_transport_rules",
    "check_raw_subscription_gets_the_cdr_bytes",
    "check_service_call_and_handler_error",
    "check_transient_local_reaches_a_late_subscriber",
    "check_transport",
    "matched_topic",
    "memory_pair",
    "two_nodes",
    "zenoh_pair",
]

#: Two contexts that reach each other on the transport under test.
ContextPair = Callable[[], AbstractAsyncContextManager[tuple[Context, Context]]]
#: One check of the suite.
Check = Callable[[ContextPair], Awaitable[None]]

E = TypeVar("E", bound=BaseException)
T = TypeVar("T")

#: How long a check waits for what must happen: a bound for a loaded machine, not a target
#: (read when a check runs, so a suite may change it).
WAIT = 30.0


class _Raised(Generic[E]):
    value: E


@contextlib.contextmanager
def _raises(error: type[E]) -> Iterator[_Raised[E]]:
    """``pytest.raises`` without pytest: the block must raise ``error``."""
    raised: _Raised[E] = _Raised()
    try:
        yield raised
    except error as exc:
        raised.value = exc
    else:
        raise AssertionError(f"{error.__name__} was not raised")


async def _first_event(
    events: AsyncIterable[object], kind: type[T], accept: Callable[[T], bool] = lambda _: True
) -> T:
    """The first event of ``kind`` (that ``accept`` takes) within :data:`WAIT` seconds."""
    with anyio.fail_after(WAIT):
        async for event in events:
            if isinstance(event, kind) and accept(event):
                return event
    raise AssertionError(f"the events ended without a {kind.__name__}")


@contextlib.asynccontextmanager
async def memory_pair() -> AsyncIterator[tuple[Context, Context]]:
    """The pair of the memory transport: one context, twice."""
    async with Context("memory") as ctx:
        yield ctx, ctx


def zenoh_pair(endpoint: str) -> ContextPair:
    """The pair factory of the Zenoh transport: two sessions of the router at ``endpoint``
    (loopback only, multicast scouting off)."""

    @contextlib.asynccontextmanager
    async def open_pair() -> AsyncIterator[tuple[Context, Context]]:
        options = zenoh_options(endpoint)
        async with Context(**options) as a, Context(**options) as b:
            yield a, b

    return open_pair


@contextlib.asynccontextmanager
async def two_nodes(
    pair: ContextPair, first: str = "talker", second: str = "listener"
) -> AsyncIterator[tuple[Node, Node]]:
    """Two running nodes, ``first`` on the pair's first context and ``second`` on its other
    one, so that what passes between them crosses the transport."""
    async with pair() as (a, b), Node(first, context=a) as one, Node(second, context=b) as other:
        yield one, other


async def matched_topic(
    talker: Node, listener: Node, topic: str, pub_qos: QoS | int = 10, sub_qos: QoS | int = 10
) -> tuple[Publisher[String], Subscription[String]]:
    """A String publisher on ``talker`` and a subscription on ``listener``, once each sees
    the other (within :data:`WAIT` seconds)."""
    pub = talker.create_publisher(String, topic, qos=pub_qos)
    sub = listener.create_subscription(String, topic, qos=sub_qos)
    assert await pub.wait_for_subscribers(1, timeout=WAIT), f"no subscriber matched on {topic}"
    assert await sub.wait_for_publishers(1, timeout=WAIT), f"no publisher matched on {topic}"
    return pub, sub


# -- topics, QoS and raw subscriptions ---------------------------------------------------------


async def check_messages_arrive_in_order_with_info(pair: ContextPair) -> None:
    """Messages arrive in order with info."""
    async with two_nodes(pair) as (talker, listener):
        pub, sub = await matched_topic(talker, listener, "chatter")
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


async def check_qos_matching_follows_the_transport_rules(pair: ContextPair) -> None:
    """A BEST_EFFORT publisher and a default (RELIABLE) subscription, by the transport's
    :class:`~aiorobo.transport.MatchRules`: under rmw_zenoh's rules (memory, Zenoh) they match
    and the message arrives, with no incompatible-QoS event; under DDS's rules they do not
    match, both ends get an IncompatibleQoS naming RELIABILITY, and only a RELIABLE
    publisher on the same topic reaches the subscription."""
    async with two_nodes(pair) as (talker, listener):
        best_effort = QoS(depth=5, reliability=Reliability.BEST_EFFORT)
        pub = talker.create_publisher(String, "lossy", qos=best_effort)
        sub = listener.create_subscription(String, "lossy", qos=QoS(depth=5))
        if talker.context.transport.rules.qos_check is None:  # rmw_zenoh's rule: all match
            assert await pub.wait_for_subscribers(1, timeout=WAIT)
            assert await sub.wait_for_publishers(1, timeout=WAIT)
            await pub.publish(String(data="seen"))
            with anyio.fail_after(WAIT):
                assert (await sub.receive()).data == "seen"
            assert not sub.incompatible and not pub.incompatible
            return
        event = await _first_event(sub.events(), IncompatibleQoS)
        assert event.policy.name == "RELIABILITY"
        await _first_event(pub.events(), IncompatibleQoS)
        reliable = talker.create_publisher(String, "lossy", qos=QoS(depth=5))
        assert await reliable.wait_for_subscribers(1, timeout=WAIT)
        await pub.publish(String(data="refused"))
        await reliable.publish(String(data="seen"))
        with anyio.fail_after(WAIT):
            assert (await sub.receive()).data == "seen"  # "refused" never reached it
        assert sub.publisher_count == 1 and pub.subscription_count == 0


#: The old name of :func:`check_qos_matching_follows_the_transport_rules`.
check_incompatible_qos_is_reported_and_nothing_is_delivered = (
    check_qos_matching_follows_the_transport_rules
)


async def check_keep_last_keeps_the_newest_and_counts_drops(pair: ContextPair) -> None:
    """Keep last keeps the newest and counts drops."""
    async with two_nodes(pair) as (talker, listener):
        pub, sub = await matched_topic(talker, listener, "burst", pub_qos=20, sub_qos=2)
        for n in range(10):
            await pub.publish(String(data=str(n)))
        await wait_until(
            lambda: sub.statistics().received + sub.statistics().dropped >= 10, timeout=WAIT
        )
        got = [sub.receive_nowait().data for _ in range(sub.statistics().queued)]
        assert got == ["8", "9"]
        assert sub.statistics().dropped == 8


async def check_keep_all_loses_nothing_under_backpressure(pair: ContextPair) -> None:
    """Keep all loses nothing under backpressure."""
    qos = QoS(depth=3, history=History.KEEP_ALL)
    async with two_nodes(pair) as (talker, listener):
        pub, sub = await matched_topic(talker, listener, "all", pub_qos=qos, sub_qos=qos)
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


async def check_keep_last_counts_every_message_it_loses(pair: ContextPair) -> None:
    """KEEP_LAST: every message sent is taken by the reader or counted as dropped."""
    async with two_nodes(pair) as (talker, listener):
        pub, sub = await matched_topic(talker, listener, "accounting", pub_qos=10, sub_qos=5)
        sent = 0
        for n in range(2000):  # far faster than the reader, which takes nothing meanwhile
            await pub.publish(String(data=str(n)))
            sent += 1
        received = 0
        with anyio.fail_after(WAIT):
            while True:  # a marker until one arrives: every earlier loss is known by then
                sent += 1
                marker = f"end {sent}"
                await pub.publish(String(data=marker))
                await anyio.sleep(0.02)  # (a polling interval, not a wait for anything)
                seen = []
                while True:
                    try:
                        seen.append(sub.receive_nowait().data)
                    except WouldBlock:
                        break
                received += len(seen)
                if marker in seen:
                    break
        stats = sub.statistics()  # received: reached the queue; taken: handed to the reader
        assert (stats.taken, stats.queued) == (received, 0)
        assert stats.dropped > 0
        assert stats.taken + stats.dropped == sent


async def check_keep_all_delivers_what_a_closing_publisher_accepted(pair: ContextPair) -> None:
    """KEEP_ALL: what a publisher accepted before it closed all arrives, in order."""
    count, big = 1000, "x" * 20_000  # big: putting one takes longer than publishing one
    qos = QoS(depth=1000, history=History.KEEP_ALL)
    async with pair() as (a, b), Node("listener", context=b) as listener:
        sub = listener.create_subscription(String, "flush", qos=qos)
        got: list[str] = []

        async def read() -> None:
            async for msg in sub:  # slower than the publisher: its queue stays full
                got.append(msg.data.split()[0])
                if len(got) == count:
                    return
                if not len(got) % 100:
                    await anyio.sleep(0.005)

        with anyio.fail_after(WAIT * 2):
            async with anyio.create_task_group() as group:
                group.start_soon(read)
                async with Node("talker", context=a) as talker:
                    pub = talker.create_publisher(String, "flush", qos=qos)
                    assert await pub.wait_for_subscribers(1, timeout=WAIT)
                    for n in range(count):
                        await pub.publish(String(data=f"{n} {big}"))
                    pub.close()  # at once: what it accepted may still be on its way
                # the talker is closed with messages on their way: the reader gets them all
        assert got == [str(n) for n in range(count)]
        assert sub.statistics().dropped == 0


async def check_transient_local_reaches_a_late_subscriber(pair: ContextPair) -> None:
    """Transient local reaches a late subscriber."""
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


async def check_raw_subscription_gets_the_cdr_bytes(pair: ContextPair) -> None:
    """Raw subscription gets the cdr bytes."""
    async with two_nodes(pair, "talker", "recorder") as (talker, recorder):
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


async def check_matched_events_follow_a_subscription_closing(pair: ContextPair) -> None:
    """Matched events follow a subscription closing."""
    async with two_nodes(pair) as (talker, listener):
        pub, sub = await matched_topic(talker, listener, "come_and_go")
        sub.close()
        event = await _first_event(pub.events(), Matched, lambda e: e.change < 0)
        assert event.current_count == 0 and pub.subscription_count == 0


# -- services, actions and the graph -----------------------------------------------------------


async def _add(request: AddTwoInts_Request) -> AddTwoInts_Response:
    if request.a < 0:
        raise ValueError("negative numbers are not served")
    return AddTwoInts.Response(sum=request.a + request.b)


async def check_service_call_and_handler_error(pair: ContextPair) -> None:
    """Service call and handler error."""
    async with two_nodes(pair, "server", "client") as (server, caller):
        server.create_service(AddTwoInts, "add_two_ints", _add)
        client = caller.create_client(AddTwoInts, "add_two_ints")
        assert await client.wait_for_service(timeout=WAIT)
        response = await client.call(AddTwoInts.Request(a=2, b=3), timeout=WAIT)
        assert response.sum == 5
        results = []

        async def call(n: int) -> None:
            r = await client.call(AddTwoInts.Request(a=n, b=n), timeout=WAIT)
            results.append(r.sum)

        async with anyio.create_task_group() as tg:
            for n in range(10):
                tg.start_soon(call, n)
        assert sorted(results) == [2 * n for n in range(10)]
        with _raises(ServiceError) as info:
            await client.call(AddTwoInts.Request(a=-1, b=0), timeout=WAIT)
        assert info.value.error_type == "ValueError"
        assert "negative numbers" in info.value.error_message


async def check_no_server_means_service_unavailable(pair: ContextPair) -> None:
    """No server means service unavailable."""
    async with pair() as (_, b), Node("client", context=b) as caller:
        client = caller.create_client(AddTwoInts, "nobody_home")
        assert not client.service_is_ready()
        with _raises(ServiceUnavailable):
            await client.call(AddTwoInts.Request(a=1, b=2), timeout=0.3)


async def check_a_server_closing_fails_the_pending_call(pair: ContextPair) -> None:
    """A server closing fails the pending call."""
    started = anyio.Event()

    async def slow(request: AddTwoInts_Request) -> AddTwoInts_Response:
        started.set()
        await anyio.sleep_forever()
        raise AssertionError("unreachable")

    async with (
        pair() as (a, b),
        Node("client", context=b) as caller,
        Node("server", context=a) as server,
    ):
        service = server.create_service(AddTwoInts, "slow", slow)
        client = caller.create_client(AddTwoInts, "slow")
        assert await client.wait_for_service(timeout=WAIT)
        with anyio.fail_after(WAIT):
            async with anyio.create_task_group() as tg:

                async def close_later() -> None:
                    await started.wait()
                    service.close()

                tg.start_soon(close_later)
                with _raises(ServiceUnavailable):
                    await client.call(AddTwoInts.Request(a=1, b=1))


async def _fibonacci(goal: Fibonacci_Goal) -> AsyncIterator[Message]:
    seq = [0, 1]
    for i in range(1, goal.order):
        seq.append(seq[i] + seq[i - 1])
        yield Fibonacci.Feedback(partial_sequence=seq)
        await anyio.sleep(0.01)
    yield Fibonacci.Result(sequence=seq)


async def check_action_goal_with_feedback_and_result(pair: ContextPair) -> None:
    """Action goal with feedback and result."""
    async with two_nodes(pair, "server", "client") as (server, caller):
        server.create_action_server(Fibonacci, "fibonacci", _fibonacci)
        action = caller.create_action_client(Fibonacci, "fibonacci")
        assert await action.wait_for_server(timeout=WAIT)
        with anyio.fail_after(WAIT):
            async with action.send_goal(Fibonacci.Goal(order=5)) as goal:
                feedback = [list(f.partial_sequence) async for f in goal]
                result = await goal.result()
        assert list(result.sequence) == [0, 1, 1, 2, 3, 5]
        assert feedback[-1] == [0, 1, 1, 2, 3, 5]
        assert len(feedback) >= 1


async def check_graph_sees_remote_nodes_endpoints_and_their_departure(pair: ContextPair) -> None:
    """Graph sees remote nodes endpoints and their departure."""
    async with pair() as (a, b), Node("observer", context=b) as observer:
        graph = observer.graph
        changes = graph.changes()
        async with Node("talker", namespace="/robot1", context=a) as talker:
            talker.create_publisher(String, "chatter", qos=7)
            talker.create_service(AddTwoInts, "add", _add)
            assert await graph.wait_for_node("/robot1/talker", timeout=WAIT)
            assert await graph.wait_for_publishers("/robot1/chatter", timeout=WAIT)
            await wait_until(lambda: graph.services("/robot1/add"), timeout=WAIT)
            (pub,) = graph.publishers("/robot1/chatter")
            assert pub.type_name == "std_msgs/msg/String"
            assert pub.qos.depth == 7
            assert pub.node_fqn == "/robot1/talker"
            assert graph.topic_names_and_types()["/robot1/chatter"] == ["std_msgs/msg/String"]
            assert graph.service_names_and_types()["/robot1/add"] == [
                "example_interfaces/srv/AddTwoInts"
            ]
        await wait_until(
            lambda: (
                "/robot1/talker" not in graph.node_names()
                and not graph.publishers("/robot1/chatter")
            ),
            timeout=WAIT,
        )
        kinds = set()
        with anyio.fail_after(WAIT):
            async for event in changes:
                kinds.add(event.kind)
                if GraphEventKind.NODE_REMOVED in kinds:
                    break
        assert {GraphEventKind.NODE_ADDED, GraphEventKind.ENDPOINT_ADDED} <= kinds


#: Every check, in a stable order.
CHECKS: tuple[Check, ...] = (
    check_messages_arrive_in_order_with_info,
    check_qos_matching_follows_the_transport_rules,
    check_keep_last_keeps_the_newest_and_counts_drops,
    check_keep_all_loses_nothing_under_backpressure,
    check_keep_last_counts_every_message_it_loses,
    check_keep_all_delivers_what_a_closing_publisher_accepted,
    check_transient_local_reaches_a_late_subscriber,
    check_raw_subscription_gets_the_cdr_bytes,
    check_matched_events_follow_a_subscription_closing,
    check_service_call_and_handler_error,
    check_no_server_means_service_unavailable,
    check_a_server_closing_fails_the_pending_call,
    check_action_goal_with_feedback_and_result,
    check_graph_sees_remote_nodes_endpoints_and_their_departure,
)


async def check_transport(pair: ContextPair) -> None:
    """Run every check of :data:`CHECKS` in turn; the first failure raises."""
    for check in CHECKS:
        await check(pair)
