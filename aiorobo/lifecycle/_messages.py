"""Conversions between the state machine's values and ``lifecycle_msgs`` messages."""

from __future__ import annotations

from typing import Any

from aiorobo.lifecycle._fsm import TRANSITIONS, Edge, State, Transition

__all__ = ["description_msg", "edge_of", "event_msg", "state_msg", "transition_msg"]


def state_msg(state: State) -> Any:
    """A ``lifecycle_msgs/msg/State``."""
    from aiorobo._msgs.lifecycle_msgs.msg import State as StateMsg

    return StateMsg(id=int(state), label=state.label)


def transition_msg(transition: Transition) -> Any:
    """A ``lifecycle_msgs/msg/Transition``."""
    from aiorobo._msgs.lifecycle_msgs.msg import Transition as TransitionMsg

    return TransitionMsg(id=int(transition), label=transition.label)


def description_msg(edge: Edge) -> Any:
    """A ``lifecycle_msgs/msg/TransitionDescription``."""
    from aiorobo._msgs.lifecycle_msgs.msg import TransitionDescription

    return TransitionDescription(
        transition=transition_msg(edge.transition),
        start_state=state_msg(edge.start),
        goal_state=state_msg(edge.goal),
    )


def event_msg(edge: Edge, timestamp_ns: int) -> Any:
    """A ``lifecycle_msgs/msg/TransitionEvent`` for taking ``edge``."""
    from aiorobo._msgs.lifecycle_msgs.msg import TransitionEvent

    return TransitionEvent(
        timestamp=max(0, timestamp_ns),
        transition=transition_msg(edge.transition),
        start_state=state_msg(edge.start),
        goal_state=state_msg(edge.goal),
    )


def edge_of(description: Any) -> Edge | None:
    """The edge a ``TransitionDescription`` or ``TransitionEvent`` names (None if it names
    ids this state machine does not know).

    rcl_lifecycle (under rclcpp and rclpy) publishes its transition events with only the
    start and goal states filled: the transition is left ``id 0, label ''`` (and the
    timestamp 0). For such an event the edge is the one of the graph from that start to
    that goal (the first, where two outcomes share them: ``shuttingdown -> finalized`` reads
    as ``transition_success``, ``errorprocessing -> finalized`` as ``transition_failure``).
    """
    try:
        transition = Transition(description.transition.id)
        start = State(description.start_state.id)
        goal = State(description.goal_state.id)
    except ValueError:
        return None
    if transition is Transition.CREATE and not description.transition.label:
        return next((e for e in TRANSITIONS if e.start is start and e.goal is goal), None)
    return Edge(transition, start, goal)
