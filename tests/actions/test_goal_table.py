"""The action server's goal table, sans IO: data in, data out (policies, cancel targets,
expiry), like the goal state machine's tests."""

from __future__ import annotations

import pytest

from aiorobo import GoalPolicy, GoalState
from aiorobo.actions._fsm import GoalEvent
from aiorobo.actions._goals import NO_GOAL_ID, CancelCode, GoalRecord, GoalTable


def gid(n: int) -> bytes:
    return bytes([n]) * 16


def table_with(policy: GoalPolicy, *stamps: int) -> tuple[GoalTable, list[GoalRecord]]:  # type: ignore[type-arg]
    table = GoalTable(policy, result_timeout=10.0)  # type: ignore[var-annotated]
    goals = [GoalRecord(gid(i + 1), stamp) for i, stamp in enumerate(stamps)]
    for goal in goals:
        table.admit(goal)
    return table, goals


def finish(goal: GoalRecord) -> None:
    goal.fsm.apply(GoalEvent.EXECUTE)
    goal.fsm.apply(GoalEvent.SUCCEED)


def test_a_goal_id_has_sixteen_bytes() -> None:
    with pytest.raises(ValueError, match="16 bytes"):
        GoalRecord(b"short", 0)


@pytest.mark.parametrize("policy", list(GoalPolicy))
def test_a_duplicate_id_is_refused_under_every_policy(policy: GoalPolicy) -> None:
    table, _ = table_with(policy, 1)
    assert table.refusal(gid(1)) == "a goal with this id exists already"
    assert table.refusal(gid(2)) is None or policy is GoalPolicy.REJECT_WHILE_BUSY
    with pytest.raises(ValueError, match="in the table already"):
        table.admit(GoalRecord(gid(1), 5))


def test_reject_while_busy_refuses_until_the_active_goal_ends() -> None:
    table, (first,) = table_with(GoalPolicy.REJECT_WHILE_BUSY, 1)
    assert table.busy
    assert table.refusal(gid(9)) == "the server is busy with another goal"
    finish(first)
    assert not table.busy
    assert table.refusal(gid(9)) is None


@pytest.mark.parametrize("policy", [GoalPolicy.PARALLEL, GoalPolicy.QUEUE])
def test_parallel_and_queue_admit_without_preempting(policy: GoalPolicy) -> None:
    table, _ = table_with(policy, 1, 2)
    assert table.admit(GoalRecord(gid(9), 3)) == []
    assert [g.id for g in table.goals] == [gid(1), gid(2), gid(9)]
    assert table.serial is (policy is GoalPolicy.QUEUE)


def test_preempt_names_the_accepted_and_executing_goals_only() -> None:
    table, (accepted, executing, canceling, done) = table_with(GoalPolicy.PREEMPT, 1, 2, 3, 4)
    executing.fsm.apply(GoalEvent.EXECUTE)
    canceling.fsm.apply(GoalEvent.CANCEL_GOAL)
    finish(done)
    assert table.admit(GoalRecord(gid(9), 5)) == [accepted, executing]
    assert table.serial


def test_cancel_with_zero_id_and_zero_stamp_names_every_goal() -> None:
    table, goals = table_with(GoalPolicy.PARALLEL, 10, 20, 30)
    plan = table.plan_cancel(NO_GOAL_ID, 0)
    assert plan.code is CancelCode.NONE
    assert list(plan.candidates) == goals


def test_cancel_by_stamp_names_goals_accepted_at_or_before_it() -> None:
    table, (a, b, _) = table_with(GoalPolicy.PARALLEL, 10, 20, 30)
    assert list(table.plan_cancel(NO_GOAL_ID, 20).candidates) == [a, b]


def test_cancel_by_id_and_stamp_names_both_the_id_first() -> None:
    table, (a, _, c) = table_with(GoalPolicy.PARALLEL, 10, 20, 30)
    assert list(table.plan_cancel(gid(3), 10).candidates) == [c, a]
    assert list(table.plan_cancel(gid(1), 10).candidates) == [a]  # not twice


def test_cancel_of_an_unknown_id_is_unknown_unless_the_stamp_names_goals() -> None:
    table, (a, _) = table_with(GoalPolicy.PARALLEL, 10, 20)
    assert table.plan_cancel(gid(7), 0).code is CancelCode.UNKNOWN_GOAL_ID
    plan = table.plan_cancel(gid(7), 15)
    assert plan.code is CancelCode.NONE and list(plan.candidates) == [a]


def test_cancel_of_ended_goals_only_is_goal_terminated() -> None:
    table, (a, b) = table_with(GoalPolicy.PARALLEL, 10, 20)
    finish(a)
    assert table.plan_cancel(gid(1), 0).code is CancelCode.GOAL_TERMINATED
    plan = table.plan_cancel(NO_GOAL_ID, 0)
    assert plan.code is CancelCode.NONE and list(plan.candidates) == [b]


def test_cancel_with_no_goals_at_all_names_none() -> None:
    table = GoalTable(GoalPolicy.PARALLEL, 1.0)  # type: ignore[var-annotated]
    plan = table.plan_cancel(NO_GOAL_ID, 0)
    assert plan.code is CancelCode.NONE and plan.candidates == ()


def test_ended_goals_expire_after_the_result_timeout() -> None:
    table, (a, b) = table_with(GoalPolicy.PARALLEL, 10, 20)
    finish(a)
    table.end(a, now=100.0)
    assert table.expire(now=109.9) == []
    assert table.expire(now=110.0) == [a]
    assert table.goals == [b] and gid(1) not in table and table.get(gid(1)) is None
    assert table.expire(now=1e9) == []  # an active goal never expires
    assert len(table) == 1


def test_record_state_follows_its_machine() -> None:
    goal = GoalRecord(gid(1), 0)
    assert goal.state is GoalState.ACCEPTED
    goal.fsm.apply(GoalEvent.CANCEL_GOAL)
    assert goal.state is GoalState.CANCELING  # type: ignore[comparison-overlap]
    assert "CANCELING" in repr(goal)
