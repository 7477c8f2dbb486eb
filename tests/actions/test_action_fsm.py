"""The goal state machine: every (state, event) pair against rcl_action's table."""

from __future__ import annotations

import itertools

import pytest

from aiorobo import AioroboError
from aiorobo.actions._fsm import (
    TERMINAL_STATES,
    TRANSITIONS,
    GoalEvent,
    GoalState,
    GoalStateMachine,
    InvalidTransition,
    transition,
)
from interfaces.action_msgs.msg import GoalStatus

S, E = GoalState, GoalEvent

#: rcl_action/src/rcl_action/goal_state_machine.c, written out independently of the module
EXPECTED = {
    (S.ACCEPTED, E.EXECUTE): S.EXECUTING,
    (S.ACCEPTED, E.CANCEL_GOAL): S.CANCELING,
    (S.EXECUTING, E.CANCEL_GOAL): S.CANCELING,
    (S.EXECUTING, E.SUCCEED): S.SUCCEEDED,
    (S.EXECUTING, E.ABORT): S.ABORTED,
    (S.CANCELING, E.SUCCEED): S.SUCCEEDED,
    (S.CANCELING, E.ABORT): S.ABORTED,
    (S.CANCELING, E.CANCELED): S.CANCELED,
}

ALL_PAIRS = list(itertools.product(GoalState, GoalEvent))


def test_state_values_are_goal_status_numbers() -> None:
    assert S.UNKNOWN == GoalStatus.STATUS_UNKNOWN == 0
    assert S.ACCEPTED == GoalStatus.STATUS_ACCEPTED == 1
    assert S.EXECUTING == GoalStatus.STATUS_EXECUTING == 2
    assert S.CANCELING == GoalStatus.STATUS_CANCELING == 3
    assert S.SUCCEEDED == GoalStatus.STATUS_SUCCEEDED == 4
    assert S.CANCELED == GoalStatus.STATUS_CANCELED == 5
    assert S.ABORTED == GoalStatus.STATUS_ABORTED == 6
    assert GoalStatus(status=S.EXECUTING).status == 2


def test_table_is_exactly_rcl_actions() -> None:
    assert dict(TRANSITIONS) == EXPECTED
    with pytest.raises(TypeError):
        TRANSITIONS[(S.SUCCEEDED, E.EXECUTE)] = S.EXECUTING  # type: ignore[index]


@pytest.mark.parametrize(("state", "event"), ALL_PAIRS, ids=lambda x: x.name)
def test_every_pair(state: GoalState, event: GoalEvent) -> None:
    machine = GoalStateMachine("g1")
    machine.state = state
    if (state, event) in EXPECTED:
        assert machine.can(event)
        assert transition(state, event) is EXPECTED[(state, event)]
        assert machine.apply(event) is EXPECTED[(state, event)]
        assert machine.state is EXPECTED[(state, event)]
    else:
        assert not machine.can(event)
        with pytest.raises(InvalidTransition) as info:
            machine.apply(event)
        assert machine.state is state  # unchanged
        err = info.value
        assert isinstance(err, AioroboError) and isinstance(err, ValueError)
        assert err.state is state and err.event is event
        assert state.name in str(err) and event.name in str(err) and "g1" in str(err)


def test_error_names_allowed_events_or_ended_goal() -> None:
    with pytest.raises(InvalidTransition, match=r"allowed: CANCEL_GOAL, EXECUTE\)"):
        transition(S.ACCEPTED, E.SUCCEED)
    with pytest.raises(InvalidTransition, match="it has ended"):
        transition(S.SUCCEEDED, E.ABORT)


def test_terminal_and_active() -> None:
    assert {S.SUCCEEDED, S.CANCELED, S.ABORTED} == TERMINAL_STATES
    assert [s.name for s in GoalState if s.terminal] == ["SUCCEEDED", "CANCELED", "ABORTED"]
    assert [s.name for s in GoalState if s.active] == ["ACCEPTED", "EXECUTING", "CANCELING"]
    for state in TERMINAL_STATES:  # nothing leaves a terminal state
        assert not any((state, e) in TRANSITIONS for e in GoalEvent)


def test_paths_through_the_machine() -> None:
    m = GoalStateMachine()
    assert m.state is S.ACCEPTED and not m.terminal
    m.apply(E.EXECUTE)
    m.apply(E.CANCEL_GOAL)
    assert m.apply(E.CANCELED) is S.CANCELED and m.terminal
    m = GoalStateMachine()
    m.apply(E.CANCEL_GOAL)  # a queued goal canceled before it ran
    assert m.apply(E.SUCCEED) is S.SUCCEEDED  # a cancel request the goal ignored
    assert "SUCCEEDED" in repr(m)
