"""The managed-node state machine of ROS 2 (design article "Managed nodes"), pure.

States and transitions carry ``lifecycle_msgs``' ids and rcl_lifecycle's labels, so they go
straight into ``lifecycle_msgs/msg/State`` and ``Transition`` messages. The table is the
article's diagram, in rcl_lifecycle's registration order (which is also the order of
``~/get_transition_graph``)::

    unconfigured --configure [1]-->      configuring
    configuring  --transition_success [10]--> inactive
    configuring  --transition_failure [11]--> unconfigured
    configuring  --transition_error [12]-->   errorprocessing
    inactive     --cleanup [2]-->        cleaningup
    cleaningup   --success [20]--> unconfigured | --failure [21]--> inactive | --error [22]
    inactive     --activate [3]-->       activating
    activating   --success [30]--> active       | --failure [31]--> inactive | --error [32]
    active       --deactivate [4]-->     deactivating
    deactivating --success [40]--> inactive     | --failure [41]--> active   | --error [42]
    unconfigured --shutdown [5]-->       shuttingdown
    inactive     --shutdown [6]-->       shuttingdown
    active       --shutdown [7]-->       shuttingdown
    shuttingdown --success [50]--> finalized    | --failure [51]--> finalized | --error [52]
    errorprocessing --success [60]--> unconfigured | --failure [61]--> finalized
                    --error [62]--> finalized

(every ``--error`` edge not written out goes to errorprocessing). Users trigger only the
transitions that start in a primary state; a transition state is left by the outcome of its
hook (:class:`Outcome`). Every other pair raises
:class:`~aiorobo.InvalidLifecycleTransition`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from types import MappingProxyType

from aiorobo._errors import InvalidLifecycleTransition

__all__ = [
    "HOOKS",
    "TRANSITIONS",
    "Edge",
    "Outcome",
    "State",
    "Transition",
    "available",
    "find",
    "finish",
    "start",
]


class State(enum.IntEnum):
    """A lifecycle state; the value is its ``lifecycle_msgs/msg/State`` id."""

    UNKNOWN = 0
    UNCONFIGURED = 1
    INACTIVE = 2
    ACTIVE = 3
    FINALIZED = 4
    CONFIGURING = 10
    CLEANING_UP = 11
    SHUTTING_DOWN = 12
    ACTIVATING = 13
    DEACTIVATING = 14
    ERROR_PROCESSING = 15

    @property
    def label(self) -> str:
        """rcl_lifecycle's label: ``unconfigured``, ``cleaningup``, ``errorprocessing`` ..."""
        return self.name.lower().replace("_", "")

    @property
    def primary(self) -> bool:
        """True for Unknown, Unconfigured, Inactive, Active and Finalized."""
        return self.value < 10


class Transition(enum.IntEnum):
    """A lifecycle transition; the value is its ``lifecycle_msgs/msg/Transition`` id."""

    CREATE = 0
    CONFIGURE = 1
    CLEANUP = 2
    ACTIVATE = 3
    DEACTIVATE = 4
    UNCONFIGURED_SHUTDOWN = 5
    INACTIVE_SHUTDOWN = 6
    ACTIVE_SHUTDOWN = 7
    DESTROY = 8
    ON_CONFIGURE_SUCCESS = 10
    ON_CONFIGURE_FAILURE = 11
    ON_CONFIGURE_ERROR = 12
    ON_CLEANUP_SUCCESS = 20
    ON_CLEANUP_FAILURE = 21
    ON_CLEANUP_ERROR = 22
    ON_ACTIVATE_SUCCESS = 30
    ON_ACTIVATE_FAILURE = 31
    ON_ACTIVATE_ERROR = 32
    ON_DEACTIVATE_SUCCESS = 40
    ON_DEACTIVATE_FAILURE = 41
    ON_DEACTIVATE_ERROR = 42
    ON_SHUTDOWN_SUCCESS = 50
    ON_SHUTDOWN_FAILURE = 51
    ON_SHUTDOWN_ERROR = 52
    ON_ERROR_SUCCESS = 60
    ON_ERROR_FAILURE = 61
    ON_ERROR_ERROR = 62
    CALLBACK_SUCCESS = 97
    CALLBACK_FAILURE = 98
    CALLBACK_ERROR = 99

    @property
    def label(self) -> str:
        """rcl_lifecycle's label: ``configure`` ... ``shutdown``, or ``transition_success``,
        ``transition_failure``, ``transition_error`` for the outcome of a hook."""
        name = self.name.lower()
        if name.endswith("shutdown"):
            return "shutdown"
        for outcome in ("success", "failure", "error"):
            if name.endswith(outcome):
                return f"transition_{outcome}"
        return name


class Outcome(enum.Enum):
    """How a hook ended: returned normally, failed (False or TransitionFailed), or raised."""

    SUCCESS = "success"
    FAILURE = "failure"
    ERROR = "error"


@dataclass(frozen=True, slots=True)
class Edge:
    """One transition of the graph: ``transition`` takes ``start`` to ``goal``
    (a ``lifecycle_msgs/msg/TransitionDescription``)."""

    transition: Transition
    start: State
    goal: State

    @property
    def outcome(self) -> Outcome | None:
        """The hook outcome this edge follows, or None for a transition users trigger."""
        label = self.transition.label
        if not label.startswith("transition_"):
            return None
        return Outcome(label.removeprefix("transition_"))


S, T = State, Transition


def _hook_edges(state: State, goals: tuple[State, State, State], first: Transition) -> list[Edge]:
    ids = (first, Transition(first + 1), Transition(first + 2))
    return [Edge(t, state, goal) for t, goal in zip(ids, goals, strict=True)]


_EDGES: list[Edge] = [
    Edge(T.CONFIGURE, S.UNCONFIGURED, S.CONFIGURING),
    *_hook_edges(
        S.CONFIGURING, (S.INACTIVE, S.UNCONFIGURED, S.ERROR_PROCESSING), T.ON_CONFIGURE_SUCCESS
    ),
    Edge(T.CLEANUP, S.INACTIVE, S.CLEANING_UP),
    *_hook_edges(
        S.CLEANING_UP, (S.UNCONFIGURED, S.INACTIVE, S.ERROR_PROCESSING), T.ON_CLEANUP_SUCCESS
    ),
    Edge(T.ACTIVATE, S.INACTIVE, S.ACTIVATING),
    *_hook_edges(S.ACTIVATING, (S.ACTIVE, S.INACTIVE, S.ERROR_PROCESSING), T.ON_ACTIVATE_SUCCESS),
    Edge(T.DEACTIVATE, S.ACTIVE, S.DEACTIVATING),
    *_hook_edges(
        S.DEACTIVATING, (S.INACTIVE, S.ACTIVE, S.ERROR_PROCESSING), T.ON_DEACTIVATE_SUCCESS
    ),
    Edge(T.UNCONFIGURED_SHUTDOWN, S.UNCONFIGURED, S.SHUTTING_DOWN),
    Edge(T.INACTIVE_SHUTDOWN, S.INACTIVE, S.SHUTTING_DOWN),
    Edge(T.ACTIVE_SHUTDOWN, S.ACTIVE, S.SHUTTING_DOWN),
    *_hook_edges(
        S.SHUTTING_DOWN, (S.FINALIZED, S.FINALIZED, S.ERROR_PROCESSING), T.ON_SHUTDOWN_SUCCESS
    ),
    *_hook_edges(
        S.ERROR_PROCESSING, (S.UNCONFIGURED, S.FINALIZED, S.FINALIZED), T.ON_ERROR_SUCCESS
    ),
]

#: The whole graph, in rcl_lifecycle's order (what ``~/get_transition_graph`` returns).
TRANSITIONS: tuple[Edge, ...] = tuple(_EDGES)

#: The hook each transition state runs (the name of the decorator and of the method).
HOOKS: MappingProxyType[State, str] = MappingProxyType(
    {
        S.CONFIGURING: "on_configure",
        S.CLEANING_UP: "on_cleanup",
        S.ACTIVATING: "on_activate",
        S.DEACTIVATING: "on_deactivate",
        S.SHUTTING_DOWN: "on_shutdown",
        S.ERROR_PROCESSING: "on_error_processing",
    }
)

del S, T


def available(state: State) -> tuple[Edge, ...]:
    """The transitions that start in ``state`` (``~/get_available_transitions``)."""
    return tuple(edge for edge in TRANSITIONS if edge.start is state)


def find(state: State, transition: int | str | Transition) -> Edge | None:
    """The edge from ``state`` for a transition id or label; None when there is none.

    ``"shutdown"`` finds the shutdown transition of ``state``; a text of digits is an id.
    """
    if isinstance(transition, str) and transition.isdigit():
        return find(state, int(transition))
    for edge in available(state):
        if isinstance(transition, str):
            if edge.transition.label == transition or edge.transition.name.lower() == transition:
                return edge
        elif edge.transition == transition:
            return edge
    return None


def start(state: State, transition: int | str | Transition, *, node: str = "") -> Edge:
    """The edge a user-triggered ``transition`` takes from the primary ``state``.

    Raises :class:`~aiorobo.InvalidLifecycleTransition` (naming the state and the valid
    transitions) when it is unknown, not valid from ``state``, or ``state`` is a transition
    state (another transition is running).
    """
    edge = find(state, transition) if state.primary else None
    if edge is None or edge.outcome is not None:
        valid = tuple(e.transition.label for e in available(state) if e.outcome is None)
        shown = transition.label if isinstance(transition, Transition) else transition
        raise InvalidLifecycleTransition(state.label, shown, valid, node=node)
    return edge


def finish(state: State, outcome: Outcome) -> Edge:
    """The edge the transition state ``state`` takes after its hook ended with ``outcome``."""
    for edge in available(state):
        if edge.outcome is outcome:
            return edge
    raise InvalidLifecycleTransition(state.label, f"transition_{outcome.value}", ())
