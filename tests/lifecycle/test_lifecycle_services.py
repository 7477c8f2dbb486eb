"""The ROS 2 services of a managed node called with raw clients in lifecycle_msgs' types, the
client side (``aiorobo.lifecycle.manage``) and the manager, in one process."""

from __future__ import annotations

from collections.abc import AsyncIterator

import anyio
import pytest

import aiorobo
from aiorobo import Context, Node
from aiorobo.lifecycle import LifecycleManager, LifecycleNode, State, Transition, manage
from interfaces.lifecycle_msgs.srv import (
    ChangeState,
    GetAvailableStates,
    GetAvailableTransitions,
    GetState,
)

pytestmark = pytest.mark.anyio


@pytest.fixture
async def ctx() -> AsyncIterator[Context]:
    async with Context(transport="memory") as context:
        yield context


async def test_raw_services(ctx: Context) -> None:
    async with LifecycleNode("camera", "/robot", context=ctx), Node("raw", context=ctx) as raw:
        changer = raw.create_client(ChangeState, "/robot/camera/change_state")
        get = raw.create_client(GetState, "/robot/camera/get_state")
        states = raw.create_client(GetAvailableStates, "/robot/camera/get_available_states")
        available = raw.create_client(
            GetAvailableTransitions, "/robot/camera/get_available_transitions"
        )
        graph = raw.create_client(GetAvailableTransitions, "/robot/camera/get_transition_graph")

        async def state() -> tuple[int, str]:
            reply = await get.call(GetState.Request(), timeout=5)
            return reply.current_state.id, reply.current_state.label

        async def change(id: int = 0, label: str = "") -> bool:
            request = ChangeState.Request(transition={"id": id, "label": label})  # type: ignore[arg-type]
            return bool((await changer.call(request, timeout=5)).success)

        assert await state() == (1, "unconfigured")
        listed = (await states.call(GetAvailableStates.Request(), timeout=5)).available_states
        assert [(s.id, s.label) for s in listed][:5] == [
            (0, "unknown"),
            (1, "unconfigured"),
            (2, "inactive"),
            (3, "active"),
            (4, "finalized"),
        ]
        assert len(listed) == 11
        edges = (
            await available.call(GetAvailableTransitions.Request(), timeout=5)
        ).available_transitions
        assert [(d.transition.id, d.transition.label, d.goal_state.label) for d in edges] == [
            (1, "configure", "configuring"),
            (5, "shutdown", "shuttingdown"),
        ]
        whole = (
            await graph.call(GetAvailableTransitions.Request(), timeout=5)
        ).available_transitions
        assert len(whole) == 25 and whole[1].transition.label == "transition_success"

        assert await change(id=3) is False  # activate is not valid from unconfigured
        assert await state() == (1, "unconfigured")
        assert await change(id=42) is False and await change(label="jump") is False
        assert await state() == (1, "unconfigured")
        assert await change(id=Transition.CONFIGURE) is True
        assert await state() == (2, "inactive")
        assert await change(id=0, label="activate") is True  # the label wins over the id
        assert await state() == (3, "active")
        assert await change(id=1, label="deactivate") is True
        assert await change(label="shutdown") is True
        assert await state() == (4, "finalized")
        assert await change(label="configure") is False


async def test_client_side(ctx: Context) -> None:
    camera_node = LifecycleNode("camera", context=ctx)

    @camera_node.on_activate
    async def activate() -> None:
        if camera_node.get_parameter("broken"):
            raise aiorobo.TransitionFailed("lens cap on")

    camera_node.declare_parameter("broken", True)
    async with camera_node, Node("operator", context=ctx) as operator:
        camera = manage(operator, "/camera")
        events = camera.transitions()
        assert await camera.wait(timeout=5)
        assert await camera.state() is State.UNCONFIGURED
        with pytest.raises(aiorobo.InvalidLifecycleTransition) as invalid:
            await camera.activate()
        assert invalid.value.state == "unconfigured"
        assert set(invalid.value.valid) == {"configure", "shutdown"}
        assert await camera.configure() is State.INACTIVE
        with pytest.raises(aiorobo.TransitionFailed) as failed:
            await camera.activate()
        assert failed.value.reason == "lens cap on" and failed.value.state == "inactive"
        camera_node.set_parameter("broken", False)
        assert await camera.activate() is State.ACTIVE
        assert [e.transition for e in await camera.available_transitions()] == [
            Transition.DEACTIVATE,
            Transition.ACTIVE_SHUTDOWN,
        ]
        assert len(await camera.transition_graph()) == 25
        assert len(await camera.available_states()) == 11
        seen = []
        async for event in events:
            seen.append((event.start, event.goal))
            if event.goal is State.ACTIVE:
                break
        assert seen == [
            (State.UNCONFIGURED, State.CONFIGURING),
            (State.CONFIGURING, State.INACTIVE),
            (State.INACTIVE, State.ACTIVATING),
            (State.ACTIVATING, State.INACTIVE),
            (State.INACTIVE, State.ACTIVATING),
            (State.ACTIVATING, State.ACTIVE),
        ]


def lifecycle_nodes(ctx: Context, log: list[str], failing: str = "") -> list[LifecycleNode]:
    nodes = []
    for name in ("map", "planner", "controller"):
        node = LifecycleNode(name, context=ctx)

        async def configure(name: str = name) -> None:
            if name == failing:
                raise aiorobo.TransitionFailed(f"{name} has no map file")
            log.append(f"configure {name}")

        async def activate(name: str = name) -> None:
            log.append(f"activate {name}")

        async def deactivate(name: str = name) -> None:
            log.append(f"deactivate {name}")

        async def cleanup(name: str = name) -> None:
            log.append(f"cleanup {name}")

        node.on_configure(configure)
        node.on_activate(activate)
        node.on_deactivate(deactivate)
        node.on_cleanup(cleanup)
        nodes.append(node)
    return nodes


async def test_manager_brings_up_in_order_and_down_in_reverse(ctx: Context) -> None:
    log: list[str] = []
    managed = lifecycle_nodes(ctx, log)
    async with managed[0], managed[1], managed[2], Node("manager", context=ctx) as node:
        manager = LifecycleManager(node, ["/map", "/planner", "/controller"], timeout=5)
        await manager.startup()
        assert [n.state for n in managed] == [State.ACTIVE] * 3
        await manager.shutdown()
        assert [n.state for n in managed] == [State.FINALIZED] * 3
    assert log == [
        "configure map",
        "configure planner",
        "configure controller",
        "activate map",
        "activate planner",
        "activate controller",
        "deactivate controller",
        "deactivate planner",
        "deactivate map",
        "cleanup controller",
        "cleanup planner",
        "cleanup map",
    ]


async def test_manager_stops_at_the_first_failure_with_its_reason(ctx: Context) -> None:
    log: list[str] = []
    managed = lifecycle_nodes(ctx, log, failing="planner")
    async with managed[0], managed[1], managed[2], Node("manager", context=ctx) as node:
        manager = LifecycleManager(node, ["/map", "/planner", "/controller"], timeout=5)
        with pytest.raises(aiorobo.TransitionFailed) as caught:
            await manager.startup()
        assert caught.value.node == "/planner"
        assert "planner has no map file" in str(caught.value)
        assert "configure" in str(caught.value)
        assert [n.state for n in managed] == [
            State.INACTIVE,
            State.UNCONFIGURED,
            State.UNCONFIGURED,
        ]
    assert log == ["configure map"]


async def test_manager_times_out_on_a_missing_node(ctx: Context) -> None:
    async with Node("manager", context=ctx) as node:
        manager = LifecycleManager(node, ["/nobody"], timeout=0.2)
        with pytest.raises(aiorobo.TransitionFailed, match="/nobody did not offer"):
            await manager.startup()
    with pytest.raises(ValueError):
        LifecycleManager(node, [])


async def test_manager_run_autostarts_and_shuts_down_when_cancelled(ctx: Context) -> None:
    log: list[str] = []
    managed = lifecycle_nodes(ctx, log)
    async with managed[0], managed[1], managed[2], Node("manager", context=ctx) as node:
        manager = LifecycleManager(node, ["/map", "/planner", "/controller"], autostart=True)
        active = anyio.Event()
        managed[2].add_transition_listener(
            lambda edge: active.set() if edge.goal is State.ACTIVE else None
        )
        async with anyio.create_task_group() as tg:
            tg.start_soon(manager.run)
            await active.wait()
            tg.cancel_scope.cancel()
        assert [n.state for n in managed] == [State.FINALIZED] * 3
    assert log[-1] == "cleanup map"


async def test_a_caller_timeout_shorter_than_the_hook_leaves_a_defined_state(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    entered, release = anyio.Event(), anyio.Event()

    @node.on_configure
    async def slow() -> None:
        entered.set()
        await release.wait()

    async with node, Node("operator", context=ctx) as operator:
        camera = aiorobo.lifecycle.manage(operator, "/camera")
        with pytest.raises(aiorobo.ServiceTimeout):
            await camera.configure(timeout=0.05)
        await entered.wait()
        assert await camera.state() is State.CONFIGURING  # the node is still taking it
        with pytest.raises(aiorobo.TransitionInProgress):
            await camera.shutdown()
        release.set()
        with anyio.fail_after(10):
            while await camera.state() is not State.INACTIVE:
                await anyio.sleep(0.01)
        assert node.state is State.INACTIVE
