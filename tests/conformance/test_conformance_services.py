"""Services, actions and the graph: the same behaviour on every transport."""

from __future__ import annotations

import anyio
import pytest
from conftest import Pair

from aiorobo import Node, ServiceError, ServiceUnavailable
from aiorobo.graph import GraphEventKind
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio
WAIT = 5.0


async def _add(request: AddTwoInts.Request) -> AddTwoInts.Response:
    if request.a < 0:
        raise ValueError("negative numbers are not served")
    return AddTwoInts.Response(sum=request.a + request.b)


async def test_service_call_and_handler_error(pair: Pair) -> None:
    async with (
        pair() as (a, b),
        Node("server", context=a) as server,
        Node("client", context=b) as caller,
    ):
        server.create_service(AddTwoInts, "add_two_ints", _add)
        client = caller.create_client(AddTwoInts, "add_two_ints")
        assert await client.wait_for_service(timeout=WAIT)
        response = await client.call(AddTwoInts.Request(a=2, b=3), timeout=WAIT)
        assert response.sum == 5
        results = []

        async def call(n: int) -> None:
            r = await client.call(AddTwoInts.Request(a=n, b=n), timeout=WAIT)
            results.append(r.sum)

        async with anyio.create_task_group() as tg:
            for n in range(10):
                tg.start_soon(call, n)
        assert sorted(results) == [2 * n for n in range(10)]
        with pytest.raises(ServiceError) as info:
            await client.call(AddTwoInts.Request(a=-1, b=0), timeout=WAIT)
        assert info.value.error_type == "ValueError"
        assert "negative numbers" in info.value.error_message


async def test_no_server_means_service_unavailable(pair: Pair) -> None:
    async with pair() as (_, b), Node("client", context=b) as caller:
        client = caller.create_client(AddTwoInts, "nobody_home")
        assert not client.service_is_ready()
        with pytest.raises(ServiceUnavailable):
            await client.call(AddTwoInts.Request(a=1, b=2), timeout=0.3)


async def test_a_server_closing_fails_the_pending_call(pair: Pair) -> None:
    started = anyio.Event()

    async def slow(request: AddTwoInts.Request) -> AddTwoInts.Response:
        started.set()
        await anyio.sleep(30)
        return AddTwoInts.Response(sum=0)

    async with (
        pair() as (a, b),
        Node("client", context=b) as caller,
        Node("server", context=a) as server,
    ):
        service = server.create_service(AddTwoInts, "slow", slow)
        client = caller.create_client(AddTwoInts, "slow")
        assert await client.wait_for_service(timeout=WAIT)
        with anyio.fail_after(WAIT):
            async with anyio.create_task_group() as tg:

                async def close_later() -> None:
                    await started.wait()
                    service.close()

                tg.start_soon(close_later)
                with pytest.raises(ServiceUnavailable):
                    await client.call(AddTwoInts.Request(a=1, b=1))


async def _fibonacci(goal: Fibonacci.Goal):  # type: ignore[no-untyped-def]
    seq = [0, 1]
    for i in range(1, goal.order):
        seq.append(seq[i] + seq[i - 1])
        yield Fibonacci.Feedback(partial_sequence=seq)
        await anyio.sleep(0.01)
    yield Fibonacci.Result(sequence=seq)


async def test_action_goal_with_feedback_and_result(pair: Pair) -> None:
    async with (
        pair() as (a, b),
        Node("server", context=a) as server,
        Node("client", context=b) as caller,
    ):
        server.create_action_server(Fibonacci, "fibonacci", _fibonacci)
        action = caller.create_action_client(Fibonacci, "fibonacci")
        assert await action.wait_for_server(timeout=WAIT)
        with anyio.fail_after(WAIT):
            async with action.send_goal(Fibonacci.Goal(order=5)) as goal:
                feedback = [list(f.partial_sequence) async for f in goal]
                result = await goal.result()
        assert list(result.sequence) == [0, 1, 1, 2, 3, 5]
        assert feedback[-1] == [0, 1, 1, 2, 3, 5]
        assert len(feedback) >= 1


async def test_graph_sees_remote_nodes_endpoints_and_their_departure(pair: Pair) -> None:
    async with pair() as (a, b), Node("observer", context=b) as observer:
        graph = observer.graph
        changes = graph.changes()
        async with Node("talker", namespace="/robot1", context=a) as talker:
            talker.create_publisher(String, "chatter", qos=7)
            talker.create_service(AddTwoInts, "add", _add)
            assert await graph.wait_for_node("/robot1/talker", timeout=WAIT)
            assert await graph.wait_for_publishers("/robot1/chatter", timeout=WAIT)
            with anyio.fail_after(WAIT):
                while not graph.services("/robot1/add"):
                    await anyio.sleep(0.02)
            (pub,) = graph.publishers("/robot1/chatter")
            assert pub.type_name == "std_msgs/msg/String"
            assert pub.qos.depth == 7
            assert pub.node_fqn == "/robot1/talker"
            assert graph.topic_names_and_types()["/robot1/chatter"] == ["std_msgs/msg/String"]
            assert graph.service_names_and_types()["/robot1/add"] == [
                "example_interfaces/srv/AddTwoInts"
            ]
        with anyio.fail_after(WAIT):
            while "/robot1/talker" in graph.node_names() or graph.publishers("/robot1/chatter"):
                await anyio.sleep(0.02)
        kinds = set()
        with anyio.fail_after(WAIT):
            async for event in changes:
                kinds.add(event.kind)
                if GraphEventKind.NODE_REMOVED in kinds:
                    break
        assert {GraphEventKind.NODE_ADDED, GraphEventKind.ENDPOINT_ADDED} <= kinds
