"""Partitions and crashes on the memory transport: each side's graph sees the other side's
endpoints go (with graph events) and come back on healing; calls across a partition, and calls
to or from a crashed node, fail with ServiceUnavailable; goals end as they do when the server
goes away."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Any

import anyio
import pytest

from aiorobo import Node, QoS, ServiceUnavailable
from aiorobo.graph import GraphEvent, GraphEventKind
from aiorobo.testing import Faults, VirtualClock
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio
WAIT = 10.0  # generous bound (wall seconds) for anything that must happen


class Sides:
    """A planner and a controller, each in its own context (its own graph view)."""

    def __init__(self, faults: Faults, clock: VirtualClock, planner: Node, controller: Node):
        self.faults, self.clock = faults, clock
        self.planner, self.controller = planner, controller


@pytest.fixture
async def sides() -> AsyncIterator[Sides]:
    clock = VirtualClock()
    async with Faults(clock=clock, seed=1) as faults:
        ctx_a, ctx_b = faults.context(), faults.context()
        async with (
            ctx_a,
            ctx_b,
            Node("planner", context=ctx_a) as planner,
            Node("controller", context=ctx_b) as controller,
        ):
            yield Sides(faults, clock, planner, controller)


def _events(node: Node) -> list[GraphEvent]:
    seen: list[GraphEvent] = []
    node.graph.add_listener(seen.append)
    return seen


def _removed(events: list[GraphEvent], kind: GraphEventKind) -> set[str]:
    return {
        (e.endpoint.node_fqn if e.endpoint else e.node.fqn)  # type: ignore[union-attr]
        for e in events
        if e.kind is kind
    }


async def test_partition_and_heal_with_graph_events_on_both_sides(sides: Sides) -> None:
    pub = sides.planner.create_publisher(String, "/plan", qos=10)
    sub = sides.controller.create_subscription(String, "/plan", qos=10)
    back = sides.controller.create_publisher(String, "/status", qos=10)
    status = sides.planner.create_subscription(String, "/status", qos=10)
    await pub.publish(String(data="before"))
    assert (await sub.receive()).data == "before"
    assert sides.planner.graph.count_subscribers("/plan") == 1
    events_a, events_b = _events(sides.planner), _events(sides.controller)

    async with sides.faults.partition({"/planner"}, {"/controller"}):
        # each side sees the other's node and endpoints go
        assert _removed(events_a, GraphEventKind.ENDPOINT_REMOVED) == {"/controller"}
        assert _removed(events_b, GraphEventKind.ENDPOINT_REMOVED) == {"/planner"}
        assert _removed(events_a, GraphEventKind.NODE_REMOVED) == {"/controller"}
        assert _removed(events_b, GraphEventKind.NODE_REMOVED) == {"/planner"}
        assert sides.planner.graph.count_subscribers("/plan") == 0
        assert sides.controller.graph.count_publishers("/plan") == 0
        assert "/controller" not in sides.planner.graph.node_names()
        assert pub.subscription_count == 0 and sub.publisher_count == 0
        await pub.publish(String(data="lost"))
        await back.publish(String(data="lost too"))
        assert sub.statistics().received == 1 and status.statistics().received == 0

    added_a = _removed(events_a, GraphEventKind.ENDPOINT_ADDED)
    added_b = _removed(events_b, GraphEventKind.ENDPOINT_ADDED)
    assert added_a == {"/controller"} and added_b == {"/planner"}
    assert sides.planner.graph.count_subscribers("/plan") == 1
    assert pub.subscription_count == 1 and sub.publisher_count == 1
    await pub.publish(String(data="after"))
    assert (await sub.receive()).data == "after"


async def test_a_pending_call_across_a_partition_fails(sides: Sides) -> None:
    entered, release = anyio.Event(), anyio.Event()

    async def slow_add(request: Any) -> Any:
        entered.set()
        await release.wait()
        return AddTwoInts.Response(sum=request.a + request.b)

    sides.controller.create_service(AddTwoInts, "/add", slow_add)
    client = sides.planner.create_client(AddTwoInts, "/add")
    assert await client.wait_for_service(timeout=WAIT)
    outcome: list[BaseException] = []

    async def call() -> None:
        try:
            await client.call(AddTwoInts.Request(a=1, b=2), timeout=WAIT)
        except ServiceUnavailable as exc:
            outcome.append(exc)

    async with anyio.create_task_group() as tg:
        tg.start_soon(call)
        with anyio.fail_after(WAIT):
            await entered.wait()
        partition = sides.faults.partition({"/planner"}, {"/controller"})
    assert len(outcome) == 1 and "partition" in str(outcome[0])
    assert not client.service_is_ready()
    with pytest.raises(ServiceUnavailable):
        await client.call(AddTwoInts.Request(a=1, b=2), timeout=0.2)
    partition.heal()
    release.set()
    assert client.service_is_ready()
    with anyio.fail_after(WAIT):
        assert (await client.call(AddTwoInts.Request(a=2, b=3))).sum == 5


async def test_crash_mid_call_fails_the_call_and_empties_the_graph(sides: Sides) -> None:
    entered = anyio.Event()

    async def never_answers(request: Any) -> Any:
        entered.set()
        await anyio.sleep_forever()

    sides.controller.create_service(AddTwoInts, "/add", never_answers)
    sides.controller.create_publisher(String, "/status", qos=10)
    client = sides.planner.create_client(AddTwoInts, "/add")
    assert await client.wait_for_service(timeout=WAIT)
    events = _events(sides.planner)
    failures: list[BaseException] = []

    async def call() -> None:
        try:
            await client.call(AddTwoInts.Request(a=1, b=2), timeout=WAIT)
        except ServiceUnavailable as exc:
            failures.append(exc)

    async with anyio.create_task_group() as tg:
        tg.start_soon(call)
        with anyio.fail_after(WAIT):
            await entered.wait()
        crash = sides.faults.crash(sides.controller)
    assert len(failures) == 1
    assert sides.planner.graph.endpoints_of_node("/controller") == []
    assert "/controller" not in sides.planner.graph.node_names()
    assert _removed(events, GraphEventKind.NODE_REMOVED) == {"/controller"}
    crash.restore()
    assert await client.wait_for_service(timeout=WAIT)
    assert "/controller" in sides.planner.graph.node_names()
    assert sides.planner.graph.count_publishers("/status") == 1


async def test_a_crashed_nodes_own_calls_fail(sides: Sides) -> None:
    async def add(request: Any) -> Any:
        return AddTwoInts.Response(sum=request.a + request.b)

    sides.controller.create_service(AddTwoInts, "/add", add)
    client = sides.planner.create_client(AddTwoInts, "/add")
    assert await client.wait_for_service(timeout=WAIT)
    with sides.faults.crash("/planner"):
        with pytest.raises(ServiceUnavailable):
            await client.call(AddTwoInts.Request(a=1, b=1), timeout=0.2)
        assert "/planner" not in sides.controller.graph.node_names()
    with anyio.fail_after(WAIT):
        assert (await client.call(AddTwoInts.Request(a=1, b=1), timeout=WAIT)).sum == 2


async def test_crash_mid_goal_ends_the_goal_as_a_vanished_server_does(sides: Sides) -> None:
    started = anyio.Event()

    async def fibonacci(goal: Any) -> Any:
        started.set()
        yield Fibonacci.Feedback(partial_sequence=[0, 1])
        await anyio.sleep_forever()
        yield Fibonacci.Result(sequence=[0, 1])

    sides.controller.create_action_server(Fibonacci, "/fibonacci", fibonacci)
    action = sides.planner.create_action_client(Fibonacci, "/fibonacci")
    with anyio.fail_after(WAIT):
        handle = await action.send_goal(Fibonacci.Goal(order=5))
        await started.wait()
        await sides.faults.wait_for_calls("/fibonacci/_action/get_result")
    sides.faults.crash("/controller")
    with anyio.fail_after(WAIT), pytest.raises(ServiceUnavailable):
        await handle.result()


async def test_a_goal_across_a_partition_ends_like_a_lost_server(sides: Sides) -> None:
    started = anyio.Event()

    async def fibonacci(goal: Any) -> Any:
        started.set()
        await anyio.sleep_forever()
        yield Fibonacci.Result(sequence=[0, 1])

    sides.controller.create_action_server(Fibonacci, "/fibonacci", fibonacci)
    action = sides.planner.create_action_client(Fibonacci, "/fibonacci")
    with anyio.fail_after(WAIT):
        handle = await action.send_goal(Fibonacci.Goal(order=5))
        await started.wait()
        await sides.faults.wait_for_calls("/fibonacci/_action/get_result")
    with (
        sides.faults.partition({"/planner"}, {"/controller"}),
        anyio.fail_after(WAIT),
        pytest.raises(ServiceUnavailable),
    ):
        await handle.result()


async def test_crash_before_a_node_creates_endpoints_keeps_them_dark() -> None:
    async with Faults(clock=VirtualClock()) as faults:
        ctx = faults.context()
        crash = faults.crash("/ghost")
        async with ctx, Node("ghost", context=ctx) as ghost, Node("eye", context=ctx) as eye:
            pub = ghost.create_publisher(String, "/x", qos=10)
            sub = eye.create_subscription(String, "/x", qos=QoS(depth=10))
            await pub.publish(String(data="unseen"))
            assert eye.graph.count_publishers("/x") == 0 and sub.statistics().received == 0
            crash.restore()
            assert eye.graph.count_publishers("/x") == 1
            await pub.publish(String(data="seen"))
            assert (await sub.receive()).data == "seen"
