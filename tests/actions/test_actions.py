"""Actions on the memory transport: goals, feedback, results, aborts, cancels, policies."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Any

import anyio
import pytest

import aiorobo
from aiorobo import (
    GoalAborted,
    GoalCanceled,
    GoalPolicy,
    GoalRejected,
    GoalState,
    Node,
    ServiceUnavailable,
)
from aiorobo.testing import wait_until
from interfaces.action_msgs.msg import GoalStatusArray
from interfaces.action_msgs.srv import CancelGoal
from interfaces.action_tutorials_interfaces.action import Fibonacci

pytestmark = pytest.mark.anyio
Goal, Result, Feedback = Fibonacci.Goal, Fibonacci.Result, Fibonacci.Feedback


def fib(order: int) -> list[int]:
    seq = [0, 1]
    for i in range(1, order):
        seq.append(seq[i] + seq[i - 1])
    return seq


async def fibonacci(goal: Any) -> AsyncIterator[Any]:
    seq = [0, 1]
    for i in range(1, goal.order):
        seq.append(seq[i] + seq[i - 1])
        yield Feedback(partial_sequence=seq)
        await anyio.sleep(0.001)
    yield Result(sequence=seq)


def gate() -> tuple[anyio.Event, Any]:
    """An execute that waits for an event, then succeeds with [order]."""
    release = anyio.Event()

    async def execute(goal: Any) -> AsyncIterator[Any]:
        await release.wait()
        yield Result(sequence=[goal.order])

    return release, execute


async def test_fibonacci_feedback_and_result() -> None:
    node = Node("server")

    @node.action(Fibonacci, "fibonacci")
    async def execute(goal):  # type: ignore[no-untyped-def]
        async for item in fibonacci(goal):
            yield item

    async with node, Node("client") as cnode:
        client = cnode.create_action_client(Fibonacci, "fibonacci")
        assert await client.wait_for_server(timeout=1)
        with anyio.fail_after(2):
            async with client.send_goal(Goal(order=5)) as handle:
                feedback = [list(fb.partial_sequence) async for fb in handle]
                result = await handle.result()
        assert feedback == [fib(k) for k in range(2, 6)]
        assert list(result.sequence) == [0, 1, 1, 2, 3, 5]
        assert handle.status is GoalState.SUCCEEDED
        # the block-less form
        handle = await client.send_goal(Goal(order=3))
        assert list((await handle.result()).sequence) == [0, 1, 1, 2]
    assert execute.__name__ == "execute"


async def test_same_fields_feedback_and_result_told_apart_by_type() -> None:
    async with Node("n") as node:

        async def execute(goal: Any) -> AsyncIterator[Any]:
            yield Feedback(partial_sequence=[1])
            yield Result(sequence=[2])

        node.create_action_server(Fibonacci, "f", execute)
        client = node.create_action_client(Fibonacci, "f")
        async with client.send_goal(Goal(order=1)) as handle:
            assert [list(f.partial_sequence) async for f in handle] == [[1]]
            assert list((await handle.result()).sequence) == [2]


@pytest.mark.parametrize("how", ["abort", "no_result", "raises", "wrong_type"])
async def test_abort_paths(how: str, caplog: pytest.LogCaptureFixture) -> None:
    async with Node("n") as node:

        async def execute(goal: Any) -> AsyncIterator[Any]:
            yield Feedback(partial_sequence=[1])
            if how == "abort":
                raise aiorobo.Abort(Result(sequence=[7]))
            if how == "raises":
                raise RuntimeError("motor on fire")
            if how == "wrong_type":
                yield Goal(order=1)

        node.create_action_server(Fibonacci, "f", execute)
        client = node.create_action_client(Fibonacci, "f")
        async with client.send_goal(Goal(order=1)) as handle:
            with pytest.raises(GoalAborted) as info:
                await handle.result()
        assert handle.status is GoalState.ABORTED
        assert list(info.value.result.sequence) == ([7] if how == "abort" else [])  # type: ignore[attr-defined]
        if how != "abort":
            assert "/f" in caplog.text


async def test_cancel_from_client_reaches_execute() -> None:
    seen: list[str] = []
    async with Node("n") as node:

        async def execute(goal: Any) -> AsyncIterator[Any]:
            seq = [0]
            try:
                while True:
                    seq.append(len(seq))
                    yield Feedback(partial_sequence=seq)
                    await anyio.sleep(0.005)
            except anyio.get_cancelled_exc_class():
                seen.append("cancelled")
                raise aiorobo.Canceled(Result(sequence=seq)) from None
            finally:
                with anyio.CancelScope(shield=True):
                    await anyio.sleep(0.01)  # cleanup that awaits
                seen.append("finally")

        server = node.create_action_server(Fibonacci, "f", execute)
        client = node.create_action_client(Fibonacci, "f")
        with anyio.fail_after(2):
            async with client.send_goal(Goal(order=1)) as handle:
                async for fb in handle:
                    if len(fb.partial_sequence) >= 3:
                        break
                response = await handle.cancel()
                assert response.return_code == CancelGoal.Response.ERROR_NONE
                assert bytes(response.goals_canceling[0].goal_id.uuid) == handle.id
                with pytest.raises(GoalCanceled) as info:
                    await handle.result()
        assert seen == ["cancelled", "finally"]
        assert handle.status is GoalState.CANCELED
        assert len(info.value.result.sequence) >= 3  # type: ignore[attr-defined]
        assert server.goals[0].state is GoalState.CANCELED


async def test_leaving_block_early_cancels_and_server_confirms() -> None:
    finally_ran = anyio.Event()
    async with Node("n") as node:

        async def execute(goal: Any) -> AsyncIterator[Any]:
            try:
                yield Feedback(partial_sequence=[1])
                await anyio.sleep_forever()
                yield Result()
            finally:
                finally_ran.set()

        server = node.create_action_server(Fibonacci, "f", execute)
        client = node.create_action_client(Fibonacci, "f")
        with anyio.fail_after(2):
            async with client.send_goal(Goal(order=1)) as handle:
                await anext(handle)
            # the block waited for the server's confirmation
            assert handle.status is GoalState.CANCELED
            assert finally_ran.is_set()
            assert server.goals[0].state is GoalState.CANCELED
            # cancelling the task that holds the goal does the same
            with anyio.move_on_after(0.05):
                async with client.send_goal(Goal(order=2)) as handle2:
                    await handle2.result()
            assert handle2.status is GoalState.CANCELED


async def test_cancel_racing_completion() -> None:
    async with Node("n") as node:

        async def execute(goal: Any) -> AsyncIterator[Any]:
            yield Result(sequence=[1])  # done at once, before any cancel can land

        node.create_action_server(Fibonacci, "f", execute)
        client = node.create_action_client(Fibonacci, "f")
        for _ in range(5):
            handle = await client.send_goal(Goal(order=1))
            response = await handle.cancel()
            assert response.return_code in (
                CancelGoal.Response.ERROR_NONE,
                CancelGoal.Response.ERROR_GOAL_TERMINATED,
            )
            try:
                result = await handle.result()
                assert list(result.sequence) == [1]
                assert handle.status is GoalState.SUCCEEDED
            except GoalCanceled:
                assert handle.status is GoalState.CANCELED


async def test_hundred_concurrent_goals() -> None:
    async with Node("n") as node:
        node.create_action_server(Fibonacci, "f", fibonacci)
        client = node.create_action_client(Fibonacci, "f")
        results: dict[int, list[int]] = {}

        async def one(k: int) -> None:
            async with client.send_goal(Goal(order=k % 40 + 1)) as handle:
                results[k] = list((await handle.result()).sequence)

        with anyio.fail_after(60):  # a bound, not a speed target
            async with anyio.create_task_group() as tg:
                for k in range(100):
                    tg.start_soon(one, k)
        assert results == {k: fib(k % 40 + 1) for k in range(100)}


async def test_reject_while_busy_and_accept_function() -> None:
    release, execute = gate()
    async with Node("n") as node:
        node.create_action_server(Fibonacci, "nav", execute, policy="reject_while_busy")

        async def accept(goal: Any) -> tuple[bool, str]:
            return goal.order > 0, "order must be positive"

        node.create_action_server(Fibonacci, "picky", fibonacci, accept=accept)
        client = node.create_action_client(Fibonacci, "nav")
        first = await client.send_goal(Goal(order=1))
        with pytest.raises(GoalRejected):
            await client.send_goal(Goal(order=2))
        release.set()
        assert list((await first.result()).sequence) == [1]
        second = await client.send_goal(Goal(order=3))  # not busy any more
        assert list((await second.result()).sequence) == [3]
        picky = node.create_action_client(Fibonacci, "picky")
        with pytest.raises(GoalRejected):
            async with picky.send_goal(Goal(order=0)):
                pytest.fail("a rejected goal never enters the block")
        assert list((await (await picky.send_goal(Goal(order=2))).result()).sequence) == fib(2)


async def test_preempt_cancels_the_running_goal() -> None:
    order_of_events: list[str] = []
    first_started = anyio.Event()
    async with Node("n") as node:

        async def execute(goal: Any) -> AsyncIterator[Any]:
            order_of_events.append(f"start {goal.order}")
            try:
                if goal.order == 1:  # runs until the second goal preempts it
                    first_started.set()
                    await anyio.sleep_forever()
            finally:
                order_of_events.append(f"end {goal.order}")
            yield Result(sequence=[goal.order])

        node.create_action_server(Fibonacci, "f", execute, policy=GoalPolicy.PREEMPT)
        client = node.create_action_client(Fibonacci, "f")
        with anyio.fail_after(2):
            first = await client.send_goal(Goal(order=1))
            await first_started.wait()
            second = await client.send_goal(Goal(order=2))
            with pytest.raises(GoalCanceled):
                await first.result()
            assert list((await second.result()).sequence) == [2]
        assert order_of_events == ["start 1", "end 1", "start 2", "end 2"]


async def test_queue_runs_goals_one_at_a_time_in_order() -> None:
    running: list[int] = []
    log: list[int] = []
    go = anyio.Event()  # the first goal runs until the test has seen the others queued
    async with Node("n") as node:

        async def execute(goal: Any) -> AsyncIterator[Any]:
            running.append(goal.order)
            assert len(running) == 1
            await go.wait()
            await anyio.sleep(0)  # a second goal running now would be seen above
            log.append(goal.order)
            running.remove(goal.order)
            yield Result(sequence=[goal.order])

        node.create_action_server(Fibonacci, "f", execute, policy="queue")
        client = node.create_action_client(Fibonacci, "f")
        handles = [await client.send_goal(Goal(order=k)) for k in range(5)]
        assert [h.status for h in handles[1:]] == [GoalState.ACCEPTED] * 4
        # a queued goal canceled before its turn never runs
        await handles[3].cancel()
        go.set()
        with anyio.fail_after(30):  # a bound for a loaded machine, not a timing
            for k, h in enumerate(handles):
                if k == 3:
                    with pytest.raises(GoalCanceled):
                        await h.result()
                else:
                    assert list((await h.result()).sequence) == [k]
        assert log == [0, 1, 2, 4]


async def test_task_group_cancelled_during_send_goal() -> None:
    started, release, decided = anyio.Event(), anyio.Event(), anyio.Event()
    async with Node("n") as node:

        async def accept(goal: Any) -> bool:
            started.set()
            try:
                await release.wait()  # still deciding when the client gives up
            finally:
                decided.set()
            return True

        server = node.create_action_server(Fibonacci, "f", gate()[1], accept=accept)
        client = node.create_action_client(Fibonacci, "f")
        async with anyio.create_task_group() as tg:
            tg.start_soon(client._send, Goal(order=1), None)
            await started.wait()
            tg.cancel_scope.cancel()
        release.set()
        await decided.wait()
        await anyio.wait_all_tasks_blocked()  # whatever the server does with it is done
        # the request was withdrawn: no goal runs on the server, no handle is left
        assert all(g.state.terminal for g in server.goals)
        assert client._handles == {}


async def test_handler_that_ignores_cancellation_for_a_while(
    caplog: pytest.LogCaptureFixture,
) -> None:
    async with Node("n") as node:
        running: list[int] = []

        async def stubborn(goal: Any) -> AsyncIterator[Any]:
            running.append(goal.order)
            try:
                await anyio.sleep_forever()
            except anyio.get_cancelled_exc_class():
                with anyio.CancelScope(shield=True):
                    await anyio.sleep(goal.order / 100)
                yield Result(sequence=[goal.order])  # finished anyway

        node.create_action_server(Fibonacci, "f", stubborn, cancel_grace=0.1)
        client = node.create_action_client(Fibonacci, "f")
        quick = await client.send_goal(Goal(order=2))  # finishes within the grace period
        slow = await client.send_goal(Goal(order=30))  # overruns it
        await wait_until(lambda: len(running) == 2)
        with anyio.fail_after(30):
            await client.cancel_all_goals()
            assert list((await quick.result()).sequence) == [2]  # CANCELING -> SUCCEEDED
            with pytest.raises(GoalCanceled):
                await slow.result()
        await wait_until(lambda: "ignored its cancellation" in caplog.text)
        await wait_until(lambda: "dropped" in caplog.text)


async def test_server_going_away_makes_result_raise_promptly() -> None:
    async with Node("client") as cnode:
        client = cnode.create_action_client(Fibonacci, "f")
        server_node = Node("server")
        async with server_node:
            server_node.create_action_server(Fibonacci, "f", gate()[1])
            handle = await client.send_goal(Goal(order=1))
            await anyio.wait_all_tasks_blocked()  # the goal is executing
        with anyio.fail_after(10):  # promptly: not after a service timeout
            with pytest.raises(ServiceUnavailable):
                await handle.result()
            assert [fb async for fb in handle] == []  # the feedback iterator ends too


async def test_status_array_contents() -> None:
    release, execute = gate()
    async with Node("n") as node:
        node.create_action_server(Fibonacci, "f", execute, policy="queue")
        client = node.create_action_client(Fibonacci, "f")
        a = await client.send_goal(Goal(order=1))
        b = await client.send_goal(Goal(order=2))
        await anyio.wait_all_tasks_blocked()  # the status array is published
        # a late subscriber gets the latest array (transient local)
        async with node.create_subscription(
            GoalStatusArray,
            "/f/_action/status",
            qos=aiorobo.QoS(depth=1, durability="transient_local"),  # type: ignore[arg-type]
        ) as status:
            array = await status.receive()
            assert [(bytes(s.goal_info.goal_id.uuid), s.status) for s in array.status_list] == [
                (a.id, GoalState.EXECUTING),
                (b.id, GoalState.ACCEPTED),
            ]
            stamp = array.status_list[0].goal_info.stamp
            assert stamp.sec == a.stamp.sec and stamp.nanosec == a.stamp.nanosec
            release.set()
            await b.result()
            seen = []  # type: ignore[var-annotated]
            while not seen or seen[-1] != [4, 4]:
                seen.append([s.status for s in (await status.receive()).status_list])
        assert a.status is GoalState.SUCCEEDED and b.status is GoalState.SUCCEEDED


async def test_cancel_by_time_stamp_all_and_return_codes() -> None:
    async with Node("n") as node:
        node.create_action_server(Fibonacci, "f", gate()[1])
        client = node.create_action_client(Fibonacci, "f")
        early = [await client.send_goal(Goal(order=k)) for k in range(3)]
        await anyio.sleep(0.01)
        late = [await client.send_goal(Goal(order=k)) for k in range(3, 5)]
        cut = early[-1].stamp
        response = await client.cancel_goals_before(cut)
        assert response.return_code == CancelGoal.Response.ERROR_NONE
        assert {bytes(g.goal_id.uuid) for g in response.goals_canceling} == {h.id for h in early}
        for h in early:
            with pytest.raises(GoalCanceled):
                await h.result()
        assert all(not h.done for h in late)
        # by id: unknown, and terminated
        from interfaces.unique_identifier_msgs.msg import UUID

        unknown = await client.cancel_goals(goal_id=UUID(uuid=bytes(range(16))))
        assert unknown.return_code == CancelGoal.Response.ERROR_UNKNOWN_GOAL_ID
        again = await early[0].cancel()
        assert again.return_code == CancelGoal.Response.ERROR_GOAL_TERMINATED
        everything = await client.cancel_all_goals()
        assert everything.return_code == CancelGoal.Response.ERROR_NONE
        assert {bytes(g.goal_id.uuid) for g in everything.goals_canceling} == {h.id for h in late}
        for h in late:
            assert await h.wait() is GoalState.CANCELED


async def test_cancel_policy_rejects() -> None:
    release, execute = gate()
    async with Node("n") as node:
        node.create_action_server(Fibonacci, "f", execute, cancel=lambda goal: False)
        client = node.create_action_client(Fibonacci, "f")
        handle = await client.send_goal(Goal(order=1))
        response = await handle.cancel()
        assert response.return_code == CancelGoal.Response.ERROR_REJECTED
        release.set()
        assert list((await handle.result()).sequence) == [1]


async def test_result_timeout_expires_goals() -> None:
    async with Node("n") as node:
        server = node.create_action_server(Fibonacci, "f", fibonacci, result_timeout=0.05)
        client = node.create_action_client(Fibonacci, "f")
        handle = await client.send_goal(Goal(order=1))
        await handle.result()
        assert len(server.goals) == 1
        await wait_until(lambda: server.goals == [])  # forgotten after result_timeout
        assert server.status_array().status_list == []


async def test_bad_arguments() -> None:
    async with Node("n") as node:

        async def not_a_generator(goal: Any) -> None: ...

        with pytest.raises(TypeError, match="async generator"):
            node.create_action_server(Fibonacci, "f", not_a_generator)
        with pytest.raises(ValueError, match="reject_while_busy"):
            node.create_action_server(Fibonacci, "f", fibonacci, policy="sometimes")
        client = node.create_action_client(Fibonacci, "f")
        with pytest.raises(TypeError, match="Fibonacci_Goal"):
            client.send_goal(Result())  # type: ignore[arg-type]


async def test_server_is_ready_needs_the_status_and_feedback_publishers_too() -> None:
    """As rcl_action checks: the three services alone are not a server a goal can be sent
    to without losing its first feedback."""

    async def never(request: Any) -> Any:
        raise AssertionError("not called")

    async with Node("services_only") as half, Node("client") as cnode:
        client = cnode.create_action_client(Fibonacci, "/fib")
        half.create_service(Fibonacci.SendGoal, "/fib/_action/send_goal", never)
        half.create_service(CancelGoal, "/fib/_action/cancel_goal", never)
        half.create_service(Fibonacci.GetResult, "/fib/_action/get_result", never)
        names = [f"/fib/_action/{name}" for name in ("send_goal", "cancel_goal", "get_result")]
        await wait_until(lambda: all(cnode.graph.services(name) for name in names))
        assert not client.server_is_ready()
        assert not await client.wait_for_server(timeout=0.05)
        async with Node("server") as server:
            server.create_action_server(Fibonacci, "/fib", fibonacci)
            assert await client.wait_for_server(timeout=10)
            assert client.server_is_ready()
