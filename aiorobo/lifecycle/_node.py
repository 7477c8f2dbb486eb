"""LifecycleNode: a managed node with ROS 2's state machine and async hooks.

Hooks are async functions registered with decorators (``@node.on_configure``) or methods of a
subclass (``async def on_configure(self, previous_state)``); a hook may take the state the
transition started from, or nothing. How a hook ends decides the next state
(:func:`aiorobo.lifecycle.finish`):

- it returns normally (or True): success;
- it returns False or raises :class:`aiorobo.TransitionFailed`: failure, back to the
  primary state the transition started from;
- it raises anything else, or runs past its timeout (it is cancelled): error, the node enters
  ErrorProcessing and ``on_error_processing`` runs: success -> Unconfigured, otherwise
  Finalized.

A transition, once started, runs to its end: cancelling the caller (or a service client
giving up) does not interrupt it; only its timeout and the node closing do. A transition
interrupted by the node closing takes the error edges to Finalized without running
``on_error_processing``. Closing a node that is Unconfigured, Inactive or Active first runs
its ``shutdown`` transition (as rclcpp does), both bounded by the node's grace period.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import AsyncIterator, Awaitable, Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

import anyio

from aiorobo._errors import (
    ClosedError,
    LifecycleError,
    TransitionFailed,
    TransitionInProgress,
)
from aiorobo._node import Node
from aiorobo._publisher import Publisher
from aiorobo._timer import wait_for_activity
from aiorobo.clock import Rate
from aiorobo.lifecycle._fsm import HOOKS, Edge, Outcome, State, Transition, available, finish, start
from aiorobo.lifecycle._messages import event_msg
from aiorobo.lifecycle._publisher import LifecyclePublisher
from aiorobo.qos import QoS

__all__ = ["LifecycleNode"]

H = TypeVar("H", bound=Callable[..., Awaitable[Any]])
M = TypeVar("M")
TransitionKey = int | str | Transition


class LifecycleNode(Node):
    """A managed node: ``LifecycleNode(name, namespace="", *, transition_timeout=None, ...)``.

    It starts Unconfigured and serves ``~/change_state``, ``~/get_state``,
    ``~/get_available_states``, ``~/get_available_transitions`` and
    ``~/get_transition_graph``, and publishes ``~/transition_event`` on every transition, as
    ROS 2's managed nodes do. Its publishers deliver only while it is Active
    (:class:`LifecyclePublisher`); its timers and ``@node.publisher`` generators run only
    while it is Active; subscriptions always deliver (handlers ask :attr:`state`).

    ``transition_timeout`` bounds every hook (seconds; None: no bound). Other keywords are
    :class:`~aiorobo.Node`'s.
    """

    publisher_class: type[Publisher[Any]] = LifecyclePublisher

    def __init__(
        self,
        name: str,
        namespace: str = "",
        *,
        transition_timeout: float | None = None,
        **options: Any,
    ) -> None:
        super().__init__(name, namespace, **options)
        _check_timeout(transition_timeout)
        self.transition_timeout = transition_timeout
        self._lifecycle = State.UNCONFIGURED
        self._hooks: dict[str, Callable[..., Awaitable[Any]]] = {}
        self._transition: Edge | None = None
        self._hook_scope: anyio.CancelScope | None = None
        self._interrupted = False
        self._finalizing = False
        self._idle: anyio.Event | None = None
        self._gate: anyio.Event | None = None
        self._events: Publisher[Any] | None = None
        self._listeners: list[Callable[[Edge], None]] = []
        self._managed: list[LifecyclePublisher[Any]] = []

    # -- state -------------------------------------------------------------------------------

    @property
    def state(self) -> State:
        """The current lifecycle state."""
        return self._lifecycle

    @property
    def is_active(self) -> bool:
        """True while the node is Active."""
        return self._lifecycle is State.ACTIVE

    @property
    def transition_in_progress(self) -> Edge | None:
        """The transition being taken (None when the node is in a primary state)."""
        return self._transition

    def available_transitions(self) -> tuple[Edge, ...]:
        """The transitions valid from the current state (``~/get_available_transitions``)."""
        return available(self._lifecycle)

    def activity_gate(self) -> anyio.Event | None:
        """Set while Active: timers and publisher generators wait for it (see Node)."""
        return self._gate

    def rate(self, hz: float) -> Rate:
        """As :meth:`Node.rate`, but each tick waits until the node is Active, so that a loop
        over it (a publisher generator's, say) runs only while Active."""
        return ActiveRate(self, hz)

    def add_transition_listener(self, listener: Callable[[Edge], None]) -> None:
        """Call ``listener(edge)`` (sync, on the event loop) after every transition taken."""
        self._listeners.append(listener)

    # -- hooks -------------------------------------------------------------------------------

    def on_configure(self, fn: H) -> H:
        """Decorate the async hook of Configuring (loads configuration, opens devices)."""
        return self._register("on_configure", fn)

    def on_activate(self, fn: H) -> H:
        """Decorate the async hook of Activating."""
        return self._register("on_activate", fn)

    def on_deactivate(self, fn: H) -> H:
        """Decorate the async hook of Deactivating."""
        return self._register("on_deactivate", fn)

    def on_cleanup(self, fn: H) -> H:
        """Decorate the async hook of CleaningUp (releases what on_configure took)."""
        return self._register("on_cleanup", fn)

    def on_shutdown(self, fn: H) -> H:
        """Decorate the async hook of ShuttingDown."""
        return self._register("on_shutdown", fn)

    def on_error_processing(self, fn: H) -> H:
        """Decorate the async hook of ErrorProcessing: return normally to recover to
        Unconfigured; return False or raise to end Finalized."""
        return self._register("on_error_processing", fn)

    def _register(self, name: str, fn: H) -> H:
        hook = fn
        if not inspect.iscoroutinefunction(fn):
            raise TypeError(f"@node.{name} needs an async function, not {fn!r}")
        self._hooks[name] = hook
        return hook

    def _hook(self, name: str) -> Callable[..., Awaitable[Any]] | None:
        if getattr(type(self), name) is not getattr(LifecycleNode, name):
            method: Callable[..., Awaitable[Any]] = getattr(self, name)  # a subclass's method
            return method
        return self._hooks.get(name)

    # -- transitions -------------------------------------------------------------------------

    async def configure(self, *, timeout: float | None = None) -> State:
        """Unconfigured -> Inactive (see :meth:`trigger`)."""
        return await self.trigger(Transition.CONFIGURE, timeout=timeout)

    async def activate(self, *, timeout: float | None = None) -> State:
        """Inactive -> Active (see :meth:`trigger`)."""
        return await self.trigger(Transition.ACTIVATE, timeout=timeout)

    async def deactivate(self, *, timeout: float | None = None) -> State:
        """Active -> Inactive (see :meth:`trigger`)."""
        return await self.trigger(Transition.DEACTIVATE, timeout=timeout)

    async def cleanup(self, *, timeout: float | None = None) -> State:
        """Inactive -> Unconfigured (see :meth:`trigger`)."""
        return await self.trigger(Transition.CLEANUP, timeout=timeout)

    async def shutdown(self, *, timeout: float | None = None) -> State:
        """Unconfigured, Inactive or Active -> Finalized (see :meth:`trigger`)."""
        return await self.trigger("shutdown", timeout=timeout)

    async def trigger(self, transition: TransitionKey, *, timeout: float | None = None) -> State:
        """Take ``transition`` (a :class:`Transition`, an id, or a label such as
        ``"configure"``) and return the primary state reached.

        Raises :class:`~aiorobo.InvalidLifecycleTransition` (nothing changes) when it is
        unknown or not valid now, :class:`~aiorobo.TransitionInProgress` while another
        transition runs, and :class:`~aiorobo.TransitionFailed` (with the reason and the
        state reached) when the hook failed or raised. ``timeout`` bounds each hook (default:
        the node's ``transition_timeout``).
        """
        if not self.running:
            raise ClosedError(f"node {self.fqn} is not running: transitions need a running node")
        if self._transition is not None:
            raise TransitionInProgress(
                f"node {self.fqn} is taking transition {self._transition.transition.label} "
                f"({self._lifecycle.label}); try again when it has finished"
            )
        edge = start(self._lifecycle, transition, node=self.fqn)
        _check_timeout(timeout)
        return await self._take(edge, self.transition_timeout if timeout is None else timeout)

    async def _take(self, edge: Edge, timeout: float | None) -> State:
        self._transition = edge
        self._idle = anyio.Event()
        label = edge.transition.label
        try:
            with anyio.CancelScope(shield=True):  # atomic: only timeouts and closing interrupt
                outcome, reason = await self._steps(edge, timeout)
        except BaseException:
            self._abandon()
            raise
        finally:
            self._transition = None
            self._idle.set()
        if outcome is Outcome.SUCCESS:
            return self._lifecycle
        self.logger.warning("transition %s failed: %s (now %s)", label, reason, self.state.label)
        raise TransitionFailed(reason, state=self._lifecycle.label, node=self.fqn)

    async def _steps(self, edge: Edge, timeout: float | None) -> tuple[Outcome, str]:
        """Enter the transition state, run its hook, take the outcome's edge (and, from
        ErrorProcessing, run its hook and take that outcome's edge)."""
        self._enter(edge)
        outcome, reason = await self._run_hook(edge.goal, edge.start, timeout)
        after = finish(edge.goal, outcome)
        self._enter(after)
        if after.goal is State.ERROR_PROCESSING:
            if self._interrupted:
                recovered, why = Outcome.ERROR, "interrupted: the node is closing"
            else:
                recovered, why = await self._run_hook(State.ERROR_PROCESSING, edge.goal, timeout)
            self._enter(finish(State.ERROR_PROCESSING, recovered))
            if recovered is not Outcome.SUCCESS:
                reason = f"{reason}; error processing: {why}"
        return outcome, reason

    async def _run_hook(
        self, state: State, previous: State, timeout: float | None
    ) -> tuple[Outcome, str]:
        """Run the hook of ``state``; return how it ended and why (for failures)."""
        name = HOOKS[state]
        hook = self._hook(name)
        if hook is None:
            return Outcome.SUCCESS, ""
        deadline = math.inf if timeout is None else anyio.current_time() + timeout
        result: Any = None
        with anyio.CancelScope(deadline=deadline) as scope:
            self._hook_scope = scope
            if self._interrupted:
                scope.cancel()
            try:
                takes_state = _takes_state(hook)
                result = await (hook(previous) if takes_state else hook())
            except TransitionFailed as failure:
                return Outcome.FAILURE, failure.reason or str(failure)
            except Exception as error:
                self.logger.error(
                    "%s of node %s raised %s: %s",
                    name,
                    self.fqn,
                    type(error).__name__,
                    error,
                    exc_info=error,
                )
                return Outcome.ERROR, f"{name} raised {type(error).__name__}: {error}"
            finally:
                self._hook_scope = None
        if scope.cancelled_caught or scope.cancel_called:
            if self._interrupted:
                return Outcome.ERROR, f"{name} was interrupted: the node is closing"
            return Outcome.ERROR, f"{name} timed out after {timeout:g} s"
        if result is False:
            return Outcome.FAILURE, f"{name} returned False"
        if isinstance(result, Outcome):
            return result, "" if result is Outcome.SUCCESS else f"{name} returned {result.value}"
        return Outcome.SUCCESS, ""

    def _abandon(self) -> None:
        """The task taking a transition was cancelled mid-hook: take the error edges of the
        table to Finalized (nothing is known about what the hook held)."""
        state = self._lifecycle
        if not state.primary:
            self._enter(finish(state, Outcome.ERROR))
        if self._lifecycle is State.ERROR_PROCESSING:
            self._enter(finish(State.ERROR_PROCESSING, Outcome.ERROR))
        self.logger.warning("a transition of node %s was interrupted: now finalized", self.fqn)

    def _enter(self, edge: Edge) -> None:
        leaving_active = self._lifecycle is State.ACTIVE
        self._lifecycle = edge.goal
        if edge.goal is State.ACTIVE:
            if self._gate is not None:
                self._gate.set()
            for endpoint in self._lifecycle_publishers():
                endpoint.on_activate()
        elif leaving_active:
            self._gate = anyio.Event()
        if self._events is not None and not self._events.closed:
            try:
                self._events.publish_nowait(event_msg(edge, self.clock.now_ns()))
            except Exception:
                self.logger.exception("node %s could not publish its transition event", self.fqn)
        for listener in list(self._listeners):
            try:
                listener(edge)
            except Exception:
                self.logger.exception("a transition listener of node %s failed", self.fqn)

    def _lifecycle_publishers(self) -> Iterator[LifecyclePublisher[Any]]:
        for publisher in self._managed:
            if not publisher.closed:
                yield publisher

    # -- endpoints ---------------------------------------------------------------------------

    def create_publisher(
        self, msg_type: type[M], topic: str, qos: QoS | int | None = None
    ) -> Publisher[M]:
        """A :class:`LifecyclePublisher` (delivers only while Active); see Node."""
        publisher = super().create_publisher(msg_type, topic, qos)
        if isinstance(publisher, LifecyclePublisher):
            self._managed.append(publisher)
        return publisher

    def create_unmanaged_publisher(
        self, msg_type: type[M], topic: str, qos: QoS | int | None = None
    ) -> Publisher[M]:
        """A plain publisher that delivers in every state (for status, diagnostics...)."""
        with self._unmanaged():
            return super().create_publisher(msg_type, topic, qos)

    def create_action_server(
        self, action_type: Any, name: str, execute: Callable[..., Any], **options: Any
    ) -> Any:
        """An action server (its feedback and status publishers are not lifecycle-managed:
        a server answers in every state; its ``execute`` may check :attr:`state`)."""
        with self._unmanaged():
            return super().create_action_server(action_type, name, execute, **options)

    @contextmanager
    def _unmanaged(self) -> Iterator[None]:
        self.publisher_class = Publisher
        try:
            yield
        finally:
            del self.publisher_class  # back to the class's LifecyclePublisher

    # -- running -----------------------------------------------------------------------------

    async def __aenter__(self) -> LifecycleNode:
        from aiorobo.lifecycle._services import serve_lifecycle

        self._gate = anyio.Event()
        await super().__aenter__()
        try:
            with self._unmanaged():
                self._events = serve_lifecycle(self)
        except BaseException as exc:
            await super().__aexit__(type(exc), exc, exc.__traceback__)
            raise
        return self

    async def __aexit__(self, exc_type: Any, exc: Any, tb: Any) -> bool | None:
        await self._finalize()
        return await super().__aexit__(exc_type, exc, tb)

    async def aclose(self) -> None:
        """Shut the node down (see the module's docstring), then close it."""
        await self._finalize()
        await super().aclose()

    async def _finalize(self) -> None:
        """Interrupt a running transition, or take ``shutdown`` from a primary state, within
        the grace period (shielded: closing also happens under cancellation)."""
        if self._finalizing or not self.running:
            return
        self._finalizing = True
        with anyio.CancelScope(shield=True), anyio.move_on_after(self.grace_period):
            if self._transition is not None and self._idle is not None:
                self._interrupted = True
                if self._hook_scope is not None:
                    self._hook_scope.cancel()
                await self._idle.wait()
            if self._lifecycle in (State.UNCONFIGURED, State.INACTIVE, State.ACTIVE):
                try:
                    bound = min(self.transition_timeout or math.inf, self.grace_period)
                    await self.trigger("shutdown", timeout=bound)
                except LifecycleError as error:
                    self.logger.warning("shutting node %s down: %s", self.fqn, error)

    def __repr__(self) -> str:
        return f"<LifecycleNode {self.fqn} {self._lifecycle.label}>"


class ActiveRate(Rate):
    """A :class:`~aiorobo.Rate` on a managed node's clock whose ticks come only while the node
    is Active (a tick due while it is not waits for the next activation)."""

    def __init__(self, node: LifecycleNode, hz: float) -> None:
        super().__init__(node.clock, hz)
        self.node = node

    def __aiter__(self) -> AsyncIterator[int]:
        return self._while_active(super().__aiter__())

    async def _while_active(self, ticks: AsyncIterator[int]) -> AsyncIterator[int]:
        async for tick in ticks:
            await wait_for_activity(self.node)
            yield tick


def _takes_state(hook: Callable[..., Any]) -> bool:
    """True when ``hook`` has a required positional parameter (it gets the previous state)."""
    for parameter in inspect.signature(hook).parameters.values():
        positional = parameter.kind in (parameter.POSITIONAL_ONLY, parameter.POSITIONAL_OR_KEYWORD)
        if positional and parameter.default is parameter.empty:
            return True
    return False


def _check_timeout(timeout: float | None) -> None:
    if timeout is not None and not (isinstance(timeout, (int, float)) and timeout > 0):
        raise ValueError(f"a transition timeout must be a positive number of seconds: {timeout!r}")
