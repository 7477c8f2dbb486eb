"""Managed nodes in one process (memory transport), on asyncio and trio: hooks and their
outcomes, timeouts, closing mid-hook, concurrent requests, lifecycle endpoints."""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from typing import Any

import anyio
import pytest

import aiorobo
from aiorobo import Context, Node
from aiorobo.lifecycle import Edge, LifecycleNode, State, Transition
from interfaces.lifecycle_msgs.msg import TransitionEvent
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio


@pytest.fixture
async def ctx() -> AsyncIterator[Context]:
    async with Context(transport="memory") as context:
        yield context


def recorder(node: LifecycleNode) -> list[Edge]:
    edges: list[Edge] = []
    node.add_transition_listener(edges.append)
    return edges


async def test_decorated_hooks_walk_the_whole_machine(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    calls: list[tuple[str, State]] = []
    for name in ("on_configure", "on_activate", "on_deactivate", "on_cleanup", "on_shutdown"):

        async def hook(previous: State, name: str = name) -> None:
            calls.append((name, previous))

        getattr(node, name)(hook)
    async with node, Node("watcher", context=ctx) as watcher:
        events = watcher.create_subscription(TransitionEvent, "/camera/transition_event", 50)
        assert node.state is State.UNCONFIGURED
        assert await node.configure() is State.INACTIVE
        assert await node.activate() is State.ACTIVE
        assert node.is_active
        assert await node.deactivate() is State.INACTIVE
        assert await node.cleanup() is State.UNCONFIGURED
        assert await node.trigger("configure") is State.INACTIVE
        assert await node.trigger(Transition.ACTIVATE) is State.ACTIVE
        assert await node.shutdown() is State.FINALIZED
        received = [await events.receive() for _ in range(14)]
    assert calls == [
        ("on_configure", State.UNCONFIGURED),
        ("on_activate", State.INACTIVE),
        ("on_deactivate", State.ACTIVE),
        ("on_cleanup", State.INACTIVE),
        ("on_configure", State.UNCONFIGURED),
        ("on_activate", State.INACTIVE),
        ("on_shutdown", State.ACTIVE),
    ]
    steps = [(e.transition.id, e.start_state.label, e.goal_state.label) for e in received]
    assert steps[:4] == [
        (1, "unconfigured", "configuring"),
        (10, "configuring", "inactive"),
        (3, "inactive", "activating"),
        (30, "activating", "active"),
    ]
    assert steps[-2:] == [(7, "active", "shuttingdown"), (50, "shuttingdown", "finalized")]
    assert received[-1].transition.label == "transition_success"
    assert all(e.timestamp > 0 for e in received)


async def test_subclass_methods_are_hooks(ctx: Context) -> None:
    class Camera(LifecycleNode):
        def __init__(self) -> None:
            super().__init__("camera", context=ctx)
            self.device: str | None = None

        async def on_configure(self, previous: State) -> None:  # type: ignore[override]
            self.device = "/dev/video0"

        async def on_cleanup(self) -> None:  # type: ignore[override]
            self.device = None

    async with Camera() as camera:
        await camera.configure()
        assert camera.device == "/dev/video0"  # type: ignore[attr-defined]
        await camera.cleanup()
        assert camera.device is None and camera.state is State.UNCONFIGURED  # type: ignore[attr-defined]


@pytest.mark.parametrize("how", ["raise", "false"])
async def test_failure_goes_back_to_the_previous_primary_state(ctx: Context, how: str) -> None:
    node = LifecycleNode("camera", context=ctx)
    errors: list[State] = []

    @node.on_activate
    async def activate() -> bool:
        if how == "raise":
            raise aiorobo.TransitionFailed("no frames yet")
        return False

    @node.on_error_processing
    async def on_error(previous: State) -> None:
        errors.append(previous)

    async with node:
        await node.configure()
        edges = recorder(node)
        with pytest.raises(aiorobo.TransitionFailed) as caught:
            await node.activate()
        assert node.state is State.INACTIVE
        assert caught.value.state == "inactive" and caught.value.node == "/camera"
        assert ("no frames yet" if how == "raise" else "returned False") in caught.value.reason
        assert [int(e.transition) for e in edges] == [3, 31]
        assert errors == []  # a failure is not an error
        assert await node.cleanup() is State.UNCONFIGURED  # still usable afterwards


async def test_an_exception_goes_through_error_processing(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    errors: list[State] = []

    @node.on_configure
    async def configure() -> None:
        raise OSError("device busy")

    @node.on_error_processing
    async def recover(previous: State) -> None:
        errors.append(previous)

    async with node:
        edges = recorder(node)
        with pytest.raises(aiorobo.TransitionFailed, match="OSError: device busy") as caught:
            await node.configure()
        assert caught.value.state == "unconfigured"
        assert node.state is State.UNCONFIGURED
        assert errors == [State.CONFIGURING]
        assert [int(e.transition) for e in edges] == [1, 12, 60]


async def test_error_processing_that_fails_ends_finalized(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)

    @node.on_deactivate
    async def deactivate() -> None:
        raise RuntimeError("stuck")

    @node.on_error_processing
    async def give_up() -> bool:
        return False

    async with node:
        await node.configure()
        await node.activate()
        edges = recorder(node)
        with pytest.raises(aiorobo.TransitionFailed, match="error processing"):
            await node.deactivate()
        assert node.state is State.FINALIZED
        assert [int(e.transition) for e in edges] == [4, 42, 61]
        with pytest.raises(aiorobo.InvalidLifecycleTransition, match="valid now: none"):
            await node.configure()


async def test_a_hook_past_its_timeout_ends_in_a_defined_state(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    finished = anyio.Event()

    @node.on_configure
    async def slow() -> None:
        try:
            await anyio.sleep_forever()
        finally:
            finished.set()

    async with node:
        with pytest.raises(aiorobo.TransitionFailed, match=r"timed out after 0\.05 s"):
            await node.configure(timeout=0.05)
        assert finished.is_set()
        assert node.state is State.UNCONFIGURED  # error processing recovered
        assert node.transition_in_progress is None


async def test_closing_the_node_mid_hook_cancels_it_and_finalizes(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    started, cleaned = anyio.Event(), anyio.Event()
    results: list[BaseException] = []

    @node.on_configure
    async def forever() -> None:
        started.set()
        try:
            await anyio.sleep_forever()
        finally:
            cleaned.set()

    async def configure() -> None:
        try:
            await node.configure()
        except aiorobo.TransitionFailed as error:
            results.append(error)

    async with anyio.create_task_group() as tg:
        async with node:
            edges = recorder(node)
            tg.start_soon(configure)
            await started.wait()
        assert cleaned.is_set()
    assert node.state is State.FINALIZED
    assert [int(e.transition) for e in edges] == [1, 12, 62]
    assert results and "interrupted" in str(results[0])


async def test_closing_an_active_node_shuts_it_down(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    shut: list[State] = []

    @node.on_shutdown
    async def shutdown(previous: State) -> None:
        shut.append(previous)

    async with node:
        await node.configure()
        await node.activate()
    assert shut == [State.ACTIVE] and node.state is State.FINALIZED


async def test_a_second_transition_while_one_runs_is_refused(ctx: Context) -> None:
    from interfaces.lifecycle_msgs.srv import ChangeState, GetState

    node = LifecycleNode("camera", context=ctx)
    entered, release = anyio.Event(), anyio.Event()

    @node.on_configure
    async def configure() -> None:
        entered.set()
        await release.wait()

    async with node, Node("client", context=ctx) as client:
        async with anyio.create_task_group() as tg:
            tg.start_soon(node.configure)
            await entered.wait()
            with pytest.raises(aiorobo.TransitionInProgress, match="configure"):
                await node.trigger("shutdown")
            change = client.create_client(ChangeState, "/camera/change_state")
            reply = await change.call(
                ChangeState.Request(transition={"id": 0, "label": "shutdown"}),  # type: ignore[arg-type]
                timeout=5,
            )
            assert reply.success is False
            state = await client.create_client(GetState, "/camera/get_state").call(
                GetState.Request(), timeout=5
            )
            assert (state.current_state.id, state.current_state.label) == (10, "configuring")
            release.set()
        assert node.state is State.INACTIVE


async def test_hooks_must_be_async(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    with pytest.raises(TypeError, match="async"):
        node.on_configure(lambda: None)  # type: ignore[arg-type,return-value, type-var]
    with pytest.raises(ValueError, match="timeout"):
        LifecycleNode("x", context=ctx, transition_timeout=0)


async def test_publishers_deliver_only_while_active(
    ctx: Context, caplog: pytest.LogCaptureFixture
) -> None:
    node = LifecycleNode("camera", context=ctx)
    async with node, Node("viewer", context=ctx) as viewer:
        sub = viewer.create_subscription(String, "/image", 10)
        pub = node.create_publisher(String, "/image")
        assert isinstance(pub, aiorobo.lifecycle.LifecyclePublisher)
        with caplog.at_level(logging.WARNING):
            await pub.publish(String(data="dropped 1"))
            pub.publish_nowait(String(data="dropped 2"))
        warnings = [r for r in caplog.records if "not activated" in r.getMessage()]
        assert len(warnings) == 1 and pub.dropped == 2 and not pub.is_activated
        await node.configure()
        await node.activate()
        await pub.publish(String(data="live"))
        assert (await sub.receive()).data == "live"
        await node.deactivate()
        caplog.clear()
        with caplog.at_level(logging.WARNING):
            await pub.publish(String(data="dropped 3"))
        assert len([r for r in caplog.records if "not activated" in r.getMessage()]) == 1
        with pytest.raises(aiorobo.WouldBlock):
            sub.receive_nowait()
        plain = node.create_unmanaged_publisher(String, "/image")
        await plain.publish(String(data="status"))
        assert (await sub.receive()).data == "status"


async def test_timers_and_generators_run_only_while_active(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    ticks: list[State] = []
    produced: list[State] = []
    reference = Node("reference", context=ctx)
    beats = 0
    beat = anyio.Event()

    @node.timer(0.005)
    def tick() -> None:
        ticks.append(node.state)

    @node.publisher(String, "/frames")
    async def frames() -> AsyncIterator[String]:
        async for n in node.rate(200):
            produced.append(node.state)
            yield String(data=str(n))

    @reference.timer(0.005)
    def count() -> None:
        nonlocal beats
        beats += 1
        beat.set()

    async def beats_pass(n: int) -> None:
        nonlocal beat
        target = beats + n
        while beats < target:
            beat = anyio.Event()
            await beat.wait()

    async with node, reference, Node("viewer", context=ctx) as viewer:
        sub = viewer.create_subscription(String, "/frames", 100)
        await beats_pass(5)
        await node.configure()
        await beats_pass(5)
        assert ticks == [] and produced == []
        await node.activate()
        await sub.receive()
        while not ticks:
            await beats_pass(1)
        await node.deactivate()
        seen_ticks, seen_frames = len(ticks), len(produced)
        while True:  # what was published while active
            try:
                sub.receive_nowait()
            except aiorobo.WouldBlock:
                break
        await beats_pass(5)
        assert len(ticks) == seen_ticks and set(ticks) == {State.ACTIVE}
        # the generator loops over node.rate(): its ticks wait while the node is not Active
        assert len(produced) == seen_frames and set(produced) == {State.ACTIVE}
        with pytest.raises(aiorobo.WouldBlock):
            sub.receive_nowait()


async def test_subscription_handlers_can_ask_the_state(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    seen: list[tuple[str, State]] = []
    got = anyio.Event()

    @node.subscription(String, "/cmd")
    async def commands(messages: Any) -> None:
        async for msg in messages:
            seen.append((msg.data, node.state))
            if len(seen) == 2:
                got.set()

    async with node, Node("operator", context=ctx) as operator:
        pub = operator.create_publisher(String, "/cmd")
        await pub.publish(String(data="a"))
        await node.configure()
        await pub.publish(String(data="b"))
        await got.wait()
    assert seen[0][0] == "a" and seen[1] == ("b", State.INACTIVE)


async def test_a_hung_on_shutdown_does_not_hang_closing(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx, grace_period=0.1)
    cancelled = anyio.Event()

    @node.on_shutdown
    async def hang() -> None:
        try:
            await anyio.sleep_forever()
        finally:
            cancelled.set()

    with anyio.fail_after(10):
        async with node:
            await node.configure()
    assert cancelled.is_set()
    assert node.state is State.UNCONFIGURED  # shutdown timed out; error processing recovered


async def test_cancelling_the_caller_does_not_interrupt_a_transition(ctx: Context) -> None:
    node = LifecycleNode("camera", context=ctx)
    entered, release = anyio.Event(), anyio.Event()

    @node.on_configure
    async def slow() -> None:
        entered.set()
        await release.wait()

    async with node, anyio.create_task_group() as tg:

        async def caller() -> None:
            with anyio.CancelScope() as scope:
                tg.start_soon(lambda: _cancel_after(entered, scope, release))
                reached.append(await node.configure())
                await anyio.sleep_forever()  # the cancellation lands here, after the transition
            assert scope.cancel_called and reached == [State.INACTIVE]

        reached: list[State] = []

        tg.start_soon(caller)


async def _cancel_after(
    entered: anyio.Event, scope: anyio.CancelScope, release: anyio.Event
) -> None:
    await entered.wait()
    scope.cancel()  # the caller gives up...
    await anyio.sleep(0)
    release.set()  # ...but the hook still ends and the transition completes
