"""Services with ``busy_poll``: queries and replies go through channels that the loop polls.

The server's queries come from a handler pump, the client's reply from the get's own channel,
polled for ``busy_poll`` seconds and then awaited in a worker thread. These tests make the
reply come long after the polling window (the handler waits for the test), so both ways of
waiting are used.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import anyio
import pytest

from aiorobo import Context, Node, ServiceError, ServiceTimeout
from aiorobo.transport.zenoh._pump import HandlerPump
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from tests.zenoh.zenoh_helpers import zenoh_options

pytestmark = pytest.mark.anyio
WAIT = 10.0
#: shorter than any round trip: every reply is awaited past the polling window
POLL = 0.000001


@asynccontextmanager
async def pair(router: str, busy_poll: float = POLL) -> AsyncIterator[tuple[Node, Node]]:
    options: dict[str, Any] = {**zenoh_options(router), "busy_poll": busy_poll}
    async with (
        Context("zenoh", **options) as a,
        Context("zenoh", **options) as b,
        Node("server", context=a) as server,
        Node("client", context=b) as client,
    ):
        yield server, client


async def test_busy_polled_calls_get_their_replies_and_errors(router: str) -> None:
    arrived, answer = anyio.Event(), anyio.Event()

    async def add(request: AddTwoInts.Request) -> AddTwoInts.Response:
        if request.a < 0:
            raise ValueError("negative")
        if request.a == 1:  # the first call: answered only once the test says so
            arrived.set()
            await answer.wait()
        return AddTwoInts.Response(sum=request.a + request.b)

    async with pair(router) as (server, client_node):
        service = server.create_service(AddTwoInts, "add", add)
        client = client_node.create_client(AddTwoInts, "add")
        assert isinstance(service._link.pump, HandlerPump)  # type: ignore[attr-defined]
        assert await client.wait_for_service(timeout=WAIT)
        results: list[int] = []

        async def first() -> None:
            reply = await client.call(AddTwoInts.Request(a=1, b=2), timeout=WAIT)
            results.append(reply.sum)

        with anyio.fail_after(WAIT):
            async with anyio.create_task_group() as tg:
                tg.start_soon(first)
                await arrived.wait()
                answer.set()
        assert results == [3]
        for n in range(2, 12):  # in a row, each polled
            reply = await client.call(AddTwoInts.Request(a=n, b=n), timeout=WAIT)
            assert reply.sum == 2 * n
        with pytest.raises(ServiceError, match="negative"):
            await client.call(AddTwoInts.Request(a=-1, b=0), timeout=WAIT)


async def test_a_busy_polled_call_times_out_and_the_next_one_works(router: str) -> None:
    hold = anyio.Event()

    async def add(request: AddTwoInts.Request) -> AddTwoInts.Response:
        if request.a == 0:
            await hold.wait()  # never answers within the call's timeout
        return AddTwoInts.Response(sum=request.a + request.b)

    async with pair(router) as (server, client_node):
        server.create_service(AddTwoInts, "add", add)
        client = client_node.create_client(AddTwoInts, "add")
        assert await client.wait_for_service(timeout=WAIT)
        with pytest.raises(ServiceTimeout):
            await client.call(AddTwoInts.Request(a=0, b=0), timeout=0.2)
        hold.set()
        reply = await client.call(AddTwoInts.Request(a=4, b=5), timeout=WAIT)
        assert reply.sum == 9


async def test_a_call_whose_time_runs_out_while_it_polls_times_out(router: str) -> None:
    """The deadline passes inside the polling window: the polling loop itself ends the call
    (no thread wait), with the service's name in the error, and the query is withdrawn."""
    hold = anyio.Event()

    async def add(request: AddTwoInts.Request) -> AddTwoInts.Response:
        if request.a == 0:
            await hold.wait()
        return AddTwoInts.Response(sum=request.a + request.b)

    async with pair(router, busy_poll=1.0) as (server, client_node):
        server.create_service(AddTwoInts, "add", add)
        client = client_node.create_client(AddTwoInts, "add")
        assert await client.wait_for_service(timeout=WAIT)
        with pytest.raises(ServiceTimeout, match=r"/add did not answer within 0\.05 s"):
            await client.call(AddTwoInts.Request(a=0, b=0), timeout=0.05)
        assert client._state() == {"pending": 0}  # type: ignore[attr-defined]
        hold.set()
        reply = await client.call(AddTwoInts.Request(a=4, b=5), timeout=WAIT)
        assert reply.sum == 9


async def test_a_busy_polled_action_gets_feedback_and_its_result(router: str) -> None:
    step = anyio.Event()

    async def fibonacci(goal: Any) -> AsyncIterator[Any]:
        yield Fibonacci.Feedback(partial_sequence=[0, 1])
        await step.wait()  # the result is asked for long before it comes
        yield Fibonacci.Result(sequence=[0, 1, 1])

    async with pair(router) as (server, client_node):
        server.create_action_server(Fibonacci, "fibonacci", fibonacci)
        action = client_node.create_action_client(Fibonacci, "fibonacci")
        with anyio.fail_after(WAIT):
            async with action.send_goal(Fibonacci.Goal(order=2)) as goal:
                async for feedback in goal:
                    assert list(feedback.partial_sequence) == [0, 1]
                    step.set()
                result = await goal.result()
        assert list(result.sequence) == [0, 1, 1]
