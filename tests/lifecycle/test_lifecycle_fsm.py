"""The state machine against the design article's diagram: every (state, transition) pair.

The expected table below is written out from the article ("Managed nodes", design.ros2.org)
and lifecycle_msgs' ids, independently of the implementation's table.
"""

from __future__ import annotations

import itertools

import pytest

import aiorobo
from aiorobo.lifecycle import (
    TRANSITIONS,
    Outcome,
    State,
    Transition,
    available,
    find,
    finish,
    start,
)
from interfaces.lifecycle_msgs.msg import State as StateMsg
from interfaces.lifecycle_msgs.msg import Transition as TransitionMsg

#: (start state id, transition id) -> goal state id, for the transitions users trigger
TRIGGERED = {
    (1, 1): 10,  # unconfigured --configure--> configuring
    (2, 2): 11,  # inactive --cleanup--> cleaningup
    (2, 3): 13,  # inactive --activate--> activating
    (3, 4): 14,  # active --deactivate--> deactivating
    (1, 5): 12,  # unconfigured --shutdown--> shuttingdown
    (2, 6): 12,  # inactive --shutdown--> shuttingdown
    (3, 7): 12,  # active --shutdown--> shuttingdown
}
#: (transition state id, hook outcome) -> (transition id, goal state id)
OUTCOMES = {
    (10, "success"): (10, 2),
    (10, "failure"): (11, 1),
    (10, "error"): (12, 15),
    (11, "success"): (20, 1),
    (11, "failure"): (21, 2),
    (11, "error"): (22, 15),
    (13, "success"): (30, 3),
    (13, "failure"): (31, 2),
    (13, "error"): (32, 15),
    (14, "success"): (40, 2),
    (14, "failure"): (41, 3),
    (14, "error"): (42, 15),
    (12, "success"): (50, 4),
    (12, "failure"): (51, 4),
    (12, "error"): (52, 15),
    (15, "success"): (60, 1),
    (15, "failure"): (61, 4),
    (15, "error"): (62, 4),
}
LABELS = {1: "configure", 2: "cleanup", 3: "activate", 4: "deactivate"}


def test_ids_and_labels_are_lifecycle_msgs_and_rcl_lifecycle() -> None:
    for state in State:
        constant = [n for n in dir(StateMsg) if getattr(StateMsg, n, None) == int(state)]
        assert any(n.endswith(state.name.replace("_", "")) for n in constant), state
    assert [s.label for s in State] == [
        "unknown",
        "unconfigured",
        "inactive",
        "active",
        "finalized",
        "configuring",
        "cleaningup",
        "shuttingdown",
        "activating",
        "deactivating",
        "errorprocessing",
    ]
    for transition in Transition:
        assert getattr(TransitionMsg, f"TRANSITION_{transition.name}") == int(transition)
    assert [s for s in State if s.primary] == [0, 1, 2, 3, 4]


def test_every_triggered_pair() -> None:
    """Every primary state x every transition id 0..99: the article's edge, or a typed error
    naming the state and the valid transitions."""
    for state, tid in itertools.product(State, range(100)):
        expected = TRIGGERED.get((int(state), tid))
        if expected is not None:
            edge = start(state, tid)
            assert (int(edge.transition), int(edge.start), int(edge.goal)) == (tid, state, expected)
            label = "shutdown" if tid in (5, 6, 7) else LABELS[tid]
            assert edge.transition.label == label
            assert start(state, label) == edge  # the label names the same edge
            continue
        with pytest.raises(aiorobo.InvalidLifecycleTransition) as caught:
            start(state, tid, node="/cam")
        error = caught.value
        assert isinstance(error, aiorobo.LifecycleError) and isinstance(error, ValueError)
        assert error.state == state.label
        valid = tuple(
            "shutdown" if t in (5, 6, 7) else LABELS[t] for (s, t) in TRIGGERED if s == int(state)
        )
        assert set(error.valid) == set(valid)
        assert f"state {state.label}" in str(error) and "/cam" in str(error)


@pytest.mark.parametrize("bad", ["", "configur", "transition_success", "destroy", "create"])
def test_unknown_or_internal_labels_are_refused(bad: str) -> None:
    for state in State:
        with pytest.raises(aiorobo.InvalidLifecycleTransition):
            start(state, bad)


def test_every_outcome_pair() -> None:
    for state, outcome in itertools.product(State, Outcome):
        expected = OUTCOMES.get((int(state), outcome.value))
        if expected is None:
            with pytest.raises(aiorobo.InvalidLifecycleTransition):
                finish(state, outcome)
            continue
        edge = finish(state, outcome)
        assert (int(edge.transition), int(edge.goal)) == expected
        assert edge.start is state and edge.outcome is outcome
        assert edge.transition.label == f"transition_{outcome.value}"


def test_graph_is_exactly_the_article_in_rcl_order() -> None:
    triggered = {
        (int(e.start), int(e.transition)): int(e.goal) for e in TRANSITIONS if not e.outcome
    }
    assert triggered == TRIGGERED
    outcomes = {
        (int(e.start), e.outcome.value): (int(e.transition), int(e.goal))
        for e in TRANSITIONS
        if e.outcome
    }
    assert outcomes == OUTCOMES
    assert [int(e.transition) for e in TRANSITIONS] == [
        1, 10, 11, 12, 2, 20, 21, 22, 3, 30, 31, 32, 4, 40, 41, 42, 5, 6, 7, 50, 51, 52, 60, 61, 62,
    ]  # fmt: skip
    assert [e.transition.label for e in available(State.UNCONFIGURED)] == ["configure", "shutdown"]
    assert [int(e.transition) for e in available(State.INACTIVE)] == [2, 3, 6]
    assert [int(e.transition) for e in available(State.ACTIVE)] == [4, 7]
    assert available(State.FINALIZED) == () and available(State.UNKNOWN) == ()
    assert find(State.ACTIVE, "shutdown") == find(State.ACTIVE, 7) == find(State.ACTIVE, "7")
