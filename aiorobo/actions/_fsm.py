"""The goal state machine of ROS 2 actions (rcl_action's ``goal_state_machine.c``), pure.

A goal starts ACCEPTED and ends in one of the terminal states SUCCEEDED, CANCELED or ABORTED.
State values are the ``action_msgs/msg/GoalStatus`` status numbers, so a :class:`GoalState`
goes straight into a status message. The table is exactly rcl_action's::

    ACCEPTED   --EXECUTE-->     EXECUTING
    ACCEPTED   --CANCEL_GOAL--> CANCELING
    EXECUTING  --CANCEL_GOAL--> CANCELING
    EXECUTING  --SUCCEED-->     SUCCEEDED
    EXECUTING  --ABORT-->       ABORTED
    CANCELING  --SUCCEED-->     SUCCEEDED
    CANCELING  --ABORT-->       ABORTED
    CANCELING  --CANCELED-->    CANCELED

Every other (state, event) pair raises :class:`InvalidTransition`.
"""

from __future__ import annotations

import enum
from types import MappingProxyType

from aiorobo._errors import InvalidTransition

__all__ = [
    "TERMINAL_STATES",
    "TRANSITIONS",
    "GoalEvent",
    "GoalState",
    "GoalStateMachine",
    "InvalidTransition",
    "transition",
]


class GoalState(enum.IntEnum):
    """A goal's state; the value is its ``action_msgs/msg/GoalStatus`` status number."""

    UNKNOWN = 0
    ACCEPTED = 1
    EXECUTING = 2
    CANCELING = 3
    SUCCEEDED = 4
    CANCELED = 5
    ABORTED = 6

    @property
    def terminal(self) -> bool:
        """True for SUCCEEDED, CANCELED and ABORTED: the goal has ended."""
        return self in TERMINAL_STATES

    @property
    def active(self) -> bool:
        """True for ACCEPTED, EXECUTING and CANCELING: the goal has not ended yet."""
        return self in _ACTIVE_STATES


class GoalEvent(enum.Enum):
    """What happens to a goal (rcl_action's ``rcl_action_goal_event_t``)."""

    EXECUTE = "execute"
    CANCEL_GOAL = "cancel_goal"
    SUCCEED = "succeed"
    ABORT = "abort"
    CANCELED = "canceled"


S, E = GoalState, GoalEvent

#: The whole state machine: (state, event) -> next state. Pairs not listed are invalid.
TRANSITIONS: MappingProxyType[tuple[GoalState, GoalEvent], GoalState] = MappingProxyType(
    {
        (S.ACCEPTED, E.EXECUTE): S.EXECUTING,
        (S.ACCEPTED, E.CANCEL_GOAL): S.CANCELING,
        (S.EXECUTING, E.CANCEL_GOAL): S.CANCELING,
        (S.EXECUTING, E.SUCCEED): S.SUCCEEDED,
        (S.EXECUTING, E.ABORT): S.ABORTED,
        (S.CANCELING, E.SUCCEED): S.SUCCEEDED,
        (S.CANCELING, E.ABORT): S.ABORTED,
        (S.CANCELING, E.CANCELED): S.CANCELED,
    }
)

#: The states a goal ends in.
TERMINAL_STATES = frozenset({S.SUCCEEDED, S.CANCELED, S.ABORTED})
_ACTIVE_STATES = frozenset({S.ACCEPTED, S.EXECUTING, S.CANCELING})

del S, E


def transition(state: GoalState, event: GoalEvent, goal: str = "") -> GoalState:
    """The state after ``event`` in ``state``; raises :class:`InvalidTransition` if not allowed.

    ``goal`` (a goal id as text) only makes the error message name the goal.
    """
    try:
        return TRANSITIONS[(state, event)]
    except KeyError:
        allowed = sorted(e.name for (s, e) in TRANSITIONS if s is state)
        raise InvalidTransition(state, event, goal, allowed) from None


class GoalStateMachine:
    """One goal's state, changed only through :meth:`apply` (starts ACCEPTED)."""

    __slots__ = ("goal", "state")

    def __init__(self, goal: str = "") -> None:
        self.goal = goal
        self.state = GoalState.ACCEPTED

    def can(self, event: GoalEvent) -> bool:
        """True if ``event`` is allowed now."""
        return (self.state, event) in TRANSITIONS

    def apply(self, event: GoalEvent) -> GoalState:
        """Take ``event``; return the new state (raises :class:`InvalidTransition`)."""
        self.state = transition(self.state, event, self.goal)
        return self.state

    @property
    def terminal(self) -> bool:
        """True once the goal has ended."""
        return self.state in TERMINAL_STATES

    def __repr__(self) -> str:
        return f"<GoalStateMachine {self.goal or '?'} {self.state.name}>"
