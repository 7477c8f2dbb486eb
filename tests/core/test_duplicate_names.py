"""Names that should be unique: one warning for two nodes of one name in a graph, and for two
servers of one service or action (as ros2 warns)."""

from __future__ import annotations

import logging
from typing import Any

import pytest

from aiorobo import Context, Node
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts

pytestmark = pytest.mark.anyio


async def _add(request: Any) -> Any:
    return AddTwoInts.Response(sum=request.a + request.b)


async def _fib(goal: Any) -> Any:
    yield Fibonacci.Result()


def _warnings(caplog: pytest.LogCaptureFixture, text: str) -> list[str]:
    return [r.getMessage() for r in caplog.records if text in r.getMessage()]


async def test_two_servers_of_a_service_and_an_action(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING):
        async with Context() as ctx, Node("a", context=ctx) as a, Node("b", context=ctx) as b:
            a.create_service(AddTwoInts, "/add_two_ints", _add)
            b.create_service(AddTwoInts, "/add_two_ints", _add)
            a.create_action_server(Fibonacci, "/fibonacci", _fib)
            b.create_action_server(Fibonacci, "/fibonacci", _fib)
            b.create_service(AddTwoInts, "/unique", _add)
    services = _warnings(caplog, "servers of the service /add_two_ints")
    actions = _warnings(caplog, "servers of the action /fibonacci")
    assert services and len(services) <= 2  # once per node that serves it
    assert actions and len(actions) <= 2
    assert "(nodes /a, /b)" in services[0]
    assert not _warnings(caplog, "/unique") and not _warnings(caplog, "_action/")
    assert not _warnings(caplog, "get_parameters")


async def test_two_nodes_of_one_name_in_one_graph(caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING):
        async with (
            Context() as ctx,
            Context(transport=ctx.transport) as other,
            Node("twin", context=ctx),
            Node("twin", context=other),
        ):
            pass
    assert _warnings(caplog, "share the exact name /twin")
