"""The client side of a managed node: its services and its events, from any node.

``camera = aiorobo.lifecycle.manage(node, "/camera")``, then ``await camera.configure()``,
``activate()``, ``deactivate()``, ``cleanup()``, ``shutdown()`` or ``trigger("...")``,
``await camera.state()``, and ``async for event in camera.transitions(): ...``. It speaks
only ROS 2's services and topic, so the managed node may be an rclcpp or rclpy one.

A ChangeState reply carries only ``success``; when it is false, the client asks the node's
state to raise the right error: :class:`~aiorobo.InvalidLifecycleTransition` (not valid from
that state), :class:`~aiorobo.TransitionInProgress`, or :class:`~aiorobo.TransitionFailed`
with the reason the node logged on ``/rosout`` (aiorobo nodes log it; others may not).
"""

from __future__ import annotations

import re
from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import anyio

from aiorobo._errors import (
    InvalidLifecycleTransition,
    TransitionFailed,
    TransitionInProgress,
)
from aiorobo.lifecycle._fsm import Edge, State, Transition, find
from aiorobo.lifecycle._messages import edge_of
from aiorobo.lifecycle._services import EVENT_QOS, TRANSITION_EVENT
from aiorobo.qos import QoS

if TYPE_CHECKING:
    from aiorobo._node import Node

__all__ = ["LifecycleClient", "LifecycleEvent", "manage"]

#: How long a failed transition waits for the node's log record that says why.
REASON_WAIT = 0.5
_TRANSITION_IDS = frozenset(int(t) for t in Transition)
_REASON = re.compile(r"^transition (?P<label>\S+) failed: (?P<reason>.*) \(now \S+\)$", re.S)


@dataclass(frozen=True, slots=True)
class LifecycleEvent:
    """One ``~/transition_event``: ``transition`` took the node from ``start`` to ``goal``
    (``timestamp`` in nanoseconds on the node's clock)."""

    transition: Transition
    start: State
    goal: State
    timestamp: int

    @property
    def edge(self) -> Edge:
        """The edge of the state machine this event took."""
        return Edge(self.transition, self.start, self.goal)


def manage(node: Node, name: str) -> LifecycleClient:
    """A client of the managed node ``name`` (``"/camera"``), through ``node`` (running)."""
    return LifecycleClient(node, name)


class LifecycleClient:
    """Drives one managed node through its ROS 2 services (see the module docstring)."""

    def __init__(self, node: Node, name: str) -> None:
        self.node = node
        self.name = node.resolve_topic_name(name)
        from aiorobo._msgs.lifecycle_msgs.srv import (
            ChangeState,
            GetAvailableStates,
            GetAvailableTransitions,
            GetState,
        )

        base = self.name.rstrip("/")
        self._change = node.create_client(ChangeState, f"{base}/change_state")
        self._get = node.create_client(GetState, f"{base}/get_state")
        self._states = node.create_client(GetAvailableStates, f"{base}/get_available_states")
        self._available = node.create_client(
            GetAvailableTransitions, f"{base}/get_available_transitions"
        )
        self._graph = node.create_client(GetAvailableTransitions, f"{base}/get_transition_graph")
        self._change_type = ChangeState
        self._reasons: list[tuple[str, str]] = []  # (label, reason) logged by the node
        self._reason_added: anyio.Event | None = None
        self._follow_rosout()

    # -- queries -----------------------------------------------------------------------------

    async def wait(self, timeout: float | None = None) -> bool:
        """Wait until the node serves its lifecycle services; False after ``timeout``."""
        with anyio.move_on_after(timeout):
            for client in (self._change, self._get, self._available):
                await client.wait_for_service()
            return True
        return False

    async def state(self, *, timeout: float | None = 5.0) -> State:
        """The node's current state (``~/get_state``)."""
        request: Any = self._get.request_type()
        response = await self._get.call(request, timeout=timeout)
        return State(response.current_state.id)

    async def available_states(self, *, timeout: float | None = 5.0) -> list[State]:
        """Every state the node knows (``~/get_available_states``)."""
        request: Any = self._states.request_type()
        response = await self._states.call(request, timeout=timeout)
        return [State(s.id) for s in response.available_states]

    async def available_transitions(self, *, timeout: float | None = 5.0) -> list[Edge]:
        """The transitions valid now (``~/get_available_transitions``)."""
        return await self._edges(self._available, timeout)

    async def transition_graph(self, *, timeout: float | None = 5.0) -> list[Edge]:
        """The node's whole transition graph (``~/get_transition_graph``)."""
        return await self._edges(self._graph, timeout)

    async def _edges(self, client: Any, timeout: float | None) -> list[Edge]:
        response = await client.call(client.request_type(), timeout=timeout)
        edges = (edge_of(d) for d in response.available_transitions)
        return [e for e in edges if e is not None]

    # -- transitions -------------------------------------------------------------------------

    async def configure(self, *, timeout: float | None = 10.0) -> State:
        """Unconfigured -> Inactive (see :meth:`trigger`)."""
        return await self.trigger(Transition.CONFIGURE, timeout=timeout)

    async def activate(self, *, timeout: float | None = 10.0) -> State:
        """Inactive -> Active (see :meth:`trigger`)."""
        return await self.trigger(Transition.ACTIVATE, timeout=timeout)

    async def deactivate(self, *, timeout: float | None = 10.0) -> State:
        """Active -> Inactive (see :meth:`trigger`)."""
        return await self.trigger(Transition.DEACTIVATE, timeout=timeout)

    async def cleanup(self, *, timeout: float | None = 10.0) -> State:
        """Inactive -> Unconfigured (see :meth:`trigger`)."""
        return await self.trigger(Transition.CLEANUP, timeout=timeout)

    async def shutdown(self, *, timeout: float | None = 10.0) -> State:
        """Unconfigured, Inactive or Active -> Finalized (see :meth:`trigger`)."""
        return await self.trigger("shutdown", timeout=timeout)

    async def trigger(
        self, transition: int | str | Transition, *, timeout: float | None = 10.0
    ) -> State:
        """Ask for ``transition`` (a Transition, an id or a label); return the state reached.

        Raises :class:`~aiorobo.ServiceTimeout` when the node does not answer within
        ``timeout`` (the node keeps taking the transition: ask :meth:`state` later), and the
        errors of the module docstring when the node refuses or the hook fails.
        """
        from aiorobo._msgs.lifecycle_msgs.msg import Transition as TransitionMsg

        if isinstance(transition, str) and transition.isdigit():
            transition = int(transition)
        if isinstance(transition, str):
            wanted, label = TransitionMsg(id=0, label=transition), transition
        else:
            number = int(transition)
            label = str(number)
            known = Transition(number) if number in _TRANSITION_IDS else None
            # With the label, an rclpy node answers success: false to a transition not valid
            # now (by id alone, its service raises); the shutdown ids share one label, so
            # they go by id (as does an id this state machine does not know).
            sent = "" if known is None or known.label == "shutdown" else known.label
            if known is not None:
                label = known.label
            wanted = TransitionMsg(id=number, label=sent)
        mark = len(self._reasons)
        request = self._change_type.Request(transition=wanted)
        response = await self._change.call(request, timeout=timeout)
        now = await self.state(timeout=timeout)
        if response.success:
            return now
        if not now.primary:
            raise TransitionInProgress(
                f"node {self.name} is {now.label}: another transition is in progress"
            )
        key: int | str | Transition = transition
        if find(now, key) is None:  # refused: not a transition of that state
            valid = tuple(e.transition.label for e in await self.available_transitions())
            raise InvalidLifecycleTransition(now.label, label, valid, node=self.name)
        reason = await self._reason_since(mark, label)
        raise TransitionFailed(reason, state=now.label, node=self.name)

    # -- events ------------------------------------------------------------------------------

    def transitions(self) -> AsyncIterator[LifecycleEvent]:
        """The node's transition events from now on (subscribed at once: none is missed
        after this call, once discovery has matched the subscription)."""
        from aiorobo._msgs.lifecycle_msgs.msg import TransitionEvent

        topic = f"{self.name.rstrip('/')}/{TRANSITION_EVENT}"
        subscription = self.node.create_subscription(TransitionEvent, topic, qos=EVENT_QOS)

        async def iterate() -> AsyncIterator[LifecycleEvent]:
            try:
                async for msg in subscription:
                    edge = edge_of(msg)
                    if edge is not None:
                        yield LifecycleEvent(edge.transition, edge.start, edge.goal, msg.timestamp)
            finally:
                subscription.close()

        return iterate()

    # -- reasons from /rosout ----------------------------------------------------------------

    def _follow_rosout(self) -> None:
        from aiorobo._msgs.rcl_interfaces.msg import Log

        logger_name = self.name.lstrip("/").replace("/", ".")
        subscription = self.node.create_subscription(Log, "/rosout", qos=QoS(depth=100))

        async def follow() -> None:
            async for record in subscription:
                if record.name != logger_name:
                    continue
                match = _REASON.match(record.msg)
                if match:
                    self._reasons.append((match["label"], match["reason"]))
                    if self._reason_added is not None:
                        self._reason_added.set()

        self.node.task()(follow)

    async def _reason_since(self, mark: int, label: str) -> str:
        with anyio.move_on_after(REASON_WAIT):
            while len(self._reasons) <= mark:
                self._reason_added = anyio.Event()
                await self._reason_added.wait()
        if len(self._reasons) > mark:
            return self._reasons[-1][1]
        return f"transition {label} failed (the node gave no reason)"
