"""The services and the topic of a managed node, named and typed as in ROS 2.

``~/change_state`` (``lifecycle_msgs/srv/ChangeState``), ``~/get_state``,
``~/get_available_states``, ``~/get_available_transitions`` and ``~/get_transition_graph``
(both ``GetAvailableTransitions``), and ``~/transition_event``
(``lifecycle_msgs/msg/TransitionEvent``, KEEP_LAST 10 as rcl_lifecycle publishes it).

As in rclcpp, a ChangeState request's label wins over its id (``ros2 service call`` leaves
the id 0), and the reply is ``success: false`` when the transition is unknown, not valid now,
already running, or its hook failed: the state is then unchanged (or where the failure led).
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any, Protocol

from aiorobo._errors import LifecycleError
from aiorobo.lifecycle._fsm import TRANSITIONS, Edge, State
from aiorobo.lifecycle._messages import description_msg, state_msg

if TYPE_CHECKING:
    from aiorobo._publisher import Publisher

__all__ = ["EVENT_QOS", "SERVICE_NAMES", "TRANSITION_EVENT", "ManagedNode", "serve_lifecycle"]

#: The services every managed node serves, relative to the node.
SERVICE_NAMES = (
    "change_state",
    "get_state",
    "get_available_states",
    "get_available_transitions",
    "get_transition_graph",
)
#: The topic of transition events, relative to the node.
TRANSITION_EVENT = "transition_event"
#: The depth rcl_lifecycle's default publisher options give the events.
EVENT_QOS = 10


class ManagedNode(Protocol):
    """What the services need of a managed node (:class:`~aiorobo.lifecycle.LifecycleNode`)."""

    @property
    def fqn(self) -> str:
        """The node's fully qualified name."""
        ...

    @property
    def state(self) -> State:
        """The current lifecycle state."""
        ...

    logger: logging.Logger

    async def trigger(self, transition: int | str, *, timeout: float | None = None) -> State:
        """Take a transition (raises a LifecycleError when it is refused or fails)."""
        ...

    def available_transitions(self) -> tuple[Edge, ...]:
        """The transitions valid now."""
        ...

    def create_service(self, srv_type: Any, name: str, handler: Any) -> Any:
        """Serve ``name``."""
        ...

    def create_publisher(self, msg_type: Any, topic: str, qos: Any = None) -> Publisher[Any]:
        """A publisher."""
        ...


def serve_lifecycle(node: ManagedNode) -> Publisher[Any]:
    """Create the five services of ``node``; return its ``~/transition_event`` publisher."""
    from aiorobo._msgs.lifecycle_msgs.msg import TransitionEvent
    from aiorobo._msgs.lifecycle_msgs.srv import (
        ChangeState,
        GetAvailableStates,
        GetAvailableTransitions,
        GetState,
    )

    base = node.fqn.rstrip("/")

    async def change_state(request: Any) -> Any:
        wanted = request.transition
        key: int | str = wanted.label if wanted.label else int(wanted.id)
        try:
            await node.trigger(key)
        except LifecycleError as error:
            node.logger.info("change_state %r refused or failed: %s", key, error)
            return ChangeState.Response(success=False)
        return ChangeState.Response(success=True)

    def get_state(request: Any) -> Any:
        return GetState.Response(current_state=state_msg(node.state))

    def get_available_states(request: Any) -> Any:
        return GetAvailableStates.Response(available_states=[state_msg(s) for s in State])

    def get_available_transitions(request: Any) -> Any:
        edges = node.available_transitions()
        return GetAvailableTransitions.Response(
            available_transitions=[description_msg(edge) for edge in edges]
        )

    def get_transition_graph(request: Any) -> Any:
        return GetAvailableTransitions.Response(
            available_transitions=[description_msg(edge) for edge in TRANSITIONS]
        )

    node.create_service(ChangeState, f"{base}/change_state", change_state)
    node.create_service(GetState, f"{base}/get_state", get_state)
    node.create_service(GetAvailableStates, f"{base}/get_available_states", get_available_states)
    node.create_service(
        GetAvailableTransitions, f"{base}/get_available_transitions", get_available_transitions
    )
    node.create_service(
        GetAvailableTransitions, f"{base}/get_transition_graph", get_transition_graph
    )
    return node.create_publisher(TransitionEvent, f"{base}/{TRANSITION_EVENT}", qos=EVENT_QOS)
