"""The client side and the manager against what rcl_lifecycle's nodes (rclcpp, rclpy) do
differently from aiorobo's: transition events with only the states filled, a change_state
service that wants a label, a node that is already Finalized. One process, memory transport;
tests/live checks the same against real rclpy."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Any

import anyio
import pytest

import aiorobo
from aiorobo import Context, Node
from aiorobo.lifecycle import LifecycleManager, LifecycleNode, State, Transition, manage
from interfaces.lifecycle_msgs.msg import State as StateMsg
from interfaces.lifecycle_msgs.msg import TransitionEvent
from interfaces.lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState

pytestmark = pytest.mark.anyio


@pytest.fixture
async def ctx() -> AsyncIterator[Context]:
    async with Context(transport="memory") as context:
        yield context


async def test_an_event_with_only_its_states_reads_as_the_edge_between_them(
    ctx: Context,
) -> None:
    async with Node("rcl_like", context=ctx) as peer, Node("operator", context=ctx) as operator:
        pub = peer.create_publisher(TransitionEvent, "/camera/transition_event", 10)
        events = manage(operator, "/camera").transitions()
        await pub.wait_for_subscribers(1, timeout=10)
        for start, goal in ((10, 2), (12, 4), (1, 10)):  # shuttingdown -> finalized: two edges
            await pub.publish(
                TransitionEvent(start_state=StateMsg(id=start), goal_state=StateMsg(id=goal))
            )
        seen = []
        with anyio.fail_after(10):
            async for event in events:
                seen.append((event.transition, event.start, event.goal, event.timestamp))
                if len(seen) == 3:
                    break
    assert seen == [
        (Transition.ON_CONFIGURE_SUCCESS, State.CONFIGURING, State.INACTIVE, 0),
        (Transition.ON_SHUTDOWN_SUCCESS, State.SHUTTING_DOWN, State.FINALIZED, 0),
        (Transition.CONFIGURE, State.UNCONFIGURED, State.CONFIGURING, 0),
    ]


async def test_a_transition_asked_by_id_is_sent_with_its_label(ctx: Context) -> None:
    received: list[tuple[int, str]] = []

    def change(request: Any) -> Any:
        received.append((request.transition.id, request.transition.label))
        return ChangeState.Response(success=True)

    def get(request: Any) -> Any:
        return GetState.Response(current_state=StateMsg(id=2, label="inactive"))

    async with Node("fake", context=ctx) as fake, Node("operator", context=ctx) as operator:
        fake.create_service(ChangeState, "/fake/change_state", change)
        fake.create_service(GetState, "/fake/get_state", get)
        fake.create_service(
            GetAvailableTransitions,
            "/fake/get_available_transitions",
            lambda request: GetAvailableTransitions.Response(),
        )
        client = manage(operator, "/fake")
        with anyio.fail_after(10):
            assert await client.wait(timeout=10)
            for asked in (3, "2", Transition.CONFIGURE, 6, 77, "cleanup"):
                assert await client.trigger(asked, timeout=10) is State.INACTIVE
    assert received == [
        (3, "activate"),
        (2, "cleanup"),
        (1, "configure"),
        (6, ""),  # the shutdown ids share one label: by id
        (77, ""),  # not an id of the state machine: as it is
        (0, "cleanup"),
    ]


async def test_the_bring_up_stops_at_a_finalized_node(ctx: Context) -> None:
    async with (
        LifecycleNode("camera", context=ctx) as camera,
        Node("manager", context=ctx) as node,
    ):
        await camera.trigger("shutdown")
        assert camera.state is State.FINALIZED
        manager = LifecycleManager(node, ["/camera"], timeout=10)
        with pytest.raises(aiorobo.TransitionFailed) as caught:
            await manager.startup()
    assert caught.value.node == "/camera"
    assert caught.value.state == "finalized"
    assert "stopped at configure of /camera: the node is finalized" in str(caught.value)
