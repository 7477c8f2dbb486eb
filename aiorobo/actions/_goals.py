"""The goal table of an action server: which goals it holds and what a request does to them,
sans IO.

The table knows goals by their 16-byte ids, each with its acceptance stamp and its
:class:`~aiorobo.actions._fsm.GoalStateMachine`. It decides, from data only:

- whether a new goal is refused (:meth:`GoalTable.refusal`): a duplicate id, or another goal
  active under :attr:`GoalPolicy.REJECT_WHILE_BUSY`;
- what admitting a goal preempts (:meth:`GoalTable.admit`): under
  :attr:`GoalPolicy.PREEMPT`, every other goal that is accepted or executing;
- which goals a ``CancelGoal`` request names, by rcl_action's rules
  (:meth:`GoalTable.plan_cancel`): a zero id and a zero stamp name every goal; a nonzero stamp
  names the goals accepted at or before it; a nonzero id names that goal (besides those of the
  stamp); and the response code when nothing can be canceled;
- when ended goals are forgotten (:meth:`GoalTable.end` sets a goal's expiry,
  :meth:`GoalTable.expire` drops the goals whose expiry passed).

Time is passed in (``now`` in seconds of whatever clock the caller sleeps on); the server
(:mod:`aiorobo.actions._server`) does the waiting, the messages and the tasks.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Generic, TypeVar

from aiorobo.actions._common import GoalPolicy, goal_id_text
from aiorobo.actions._fsm import GoalState, GoalStateMachine

__all__ = ["CancelCode", "CancelPlan", "GoalRecord", "GoalTable"]

R = TypeVar("R", bound="GoalRecord")

#: the all-zero goal id of a CancelGoal request that names no particular goal
NO_GOAL_ID = bytes(16)


class CancelCode(enum.IntEnum):
    """``action_msgs/srv/CancelGoal`` response codes."""

    NONE = 0
    REJECTED = 1
    UNKNOWN_GOAL_ID = 2
    GOAL_TERMINATED = 3


class GoalRecord:
    """What the table knows of one goal: id, acceptance stamp, state machine, whether a
    cancel was requested, and (once ended) when it expires."""

    def __init__(self, goal_id: bytes, stamp_ns: int) -> None:
        if len(goal_id) != 16:
            raise ValueError(f"a goal id has 16 bytes, not {len(goal_id)}")
        self.id = goal_id
        self.stamp_ns = stamp_ns
        self.fsm = GoalStateMachine(goal_id_text(goal_id))
        self.cancel_requested = False
        self.expires_at: float | None = None

    @property
    def state(self) -> GoalState:
        """The goal's current state."""
        return self.fsm.state

    def __repr__(self) -> str:
        return f"<GoalRecord {self.fsm.goal} {self.state.name}>"


@dataclass(frozen=True, slots=True)
class CancelPlan(Generic[R]):
    """What a CancelGoal request does: ``code`` is NONE when ``candidates`` (the active goals
    it names, in order) may be asked to cancel; otherwise the response code to send now."""

    code: CancelCode
    candidates: tuple[R, ...] = ()


class GoalTable(Generic[R]):
    """The goals of one action server under one :class:`GoalPolicy` (records of type ``R``,
    a :class:`GoalRecord` or a subclass carrying the server's own state)."""

    def __init__(self, policy: GoalPolicy, result_timeout: float) -> None:
        self.policy = policy
        #: seconds an ended goal (and its result) stays in the table
        self.result_timeout = result_timeout
        self._goals: dict[bytes, R] = {}

    # -- reading -----------------------------------------------------------------------------

    def __len__(self) -> int:
        return len(self._goals)

    def __contains__(self, goal_id: object) -> bool:
        return goal_id in self._goals

    def get(self, goal_id: bytes) -> R | None:
        """The goal with this id, if the table holds it."""
        return self._goals.get(goal_id)

    @property
    def goals(self) -> list[R]:
        """Every goal held, in the order they were admitted."""
        return list(self._goals.values())

    @property
    def busy(self) -> bool:
        """True while some goal is active (accepted, executing or canceling)."""
        return any(g.state.active for g in self._goals.values())

    @property
    def serial(self) -> bool:
        """True if goals execute one at a time (QUEUE and PREEMPT)."""
        return self.policy in (GoalPolicy.QUEUE, GoalPolicy.PREEMPT)

    # -- new goals ---------------------------------------------------------------------------

    def refusal(self, goal_id: bytes) -> str | None:
        """Why a new goal with this id is refused, or None if the policy allows it."""
        if goal_id in self._goals:
            return "a goal with this id exists already"
        if self.policy is GoalPolicy.REJECT_WHILE_BUSY and self.busy:
            return "the server is busy with another goal"
        return None

    def admit(self, goal: R) -> list[R]:
        """Hold ``goal`` (ACCEPTED); return the goals it preempts (to cancel), oldest first."""
        if goal.id in self._goals:
            raise ValueError(f"goal {goal.fsm.goal} is in the table already")
        preempted: list[R] = []
        if self.policy is GoalPolicy.PREEMPT:
            preempted = [
                g
                for g in self._goals.values()
                if g.state in (GoalState.ACCEPTED, GoalState.EXECUTING)
            ]
        self._goals[goal.id] = goal
        return preempted

    # -- cancel ------------------------------------------------------------------------------

    def targets(self, goal_id: bytes, stamp_ns: int) -> tuple[list[R], bool]:
        """The goals a CancelGoal request names (rcl_action's rules), and whether the id it
        names is unknown."""
        by_id = goal_id != NO_GOAL_ID
        if not by_id and stamp_ns == 0:
            return list(self._goals.values()), False
        targets = [g for g in self._goals.values() if stamp_ns and g.stamp_ns <= stamp_ns]
        unknown = False
        if by_id:
            goal = self._goals.get(goal_id)
            if goal is None:
                unknown = True
            elif goal not in targets:
                targets.insert(0, goal)
        return targets, unknown

    def plan_cancel(self, goal_id: bytes, stamp_ns: int) -> CancelPlan[R]:
        """What a CancelGoal request for ``goal_id``/``stamp_ns`` does (see the module)."""
        targets, unknown = self.targets(goal_id, stamp_ns)
        if unknown and not targets:
            return CancelPlan(CancelCode.UNKNOWN_GOAL_ID)
        active = tuple(g for g in targets if g.state.active)
        if targets and not active:
            return CancelPlan(CancelCode.GOAL_TERMINATED)
        return CancelPlan(CancelCode.NONE, active)

    # -- ending and expiry -------------------------------------------------------------------

    def end(self, goal: R, now: float) -> None:
        """Note that ``goal`` ended at ``now``: it expires ``result_timeout`` later."""
        goal.expires_at = now + self.result_timeout

    def expire(self, now: float) -> list[R]:
        """Drop and return the ended goals whose expiry is at or before ``now``."""
        gone = [g for g in self._goals.values() if g.expires_at is not None and g.expires_at <= now]
        for goal in gone:
            del self._goals[goal.id]
        return gone
