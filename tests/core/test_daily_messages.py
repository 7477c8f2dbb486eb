"""Small mistakes get messages that say what to do: a service type used as a message, a type
name string, a parameter out of range, a rejected goal's reason."""

from __future__ import annotations

from typing import Any

import pytest

from aiorobo import Context, GoalRejected, Node, ParameterError
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio


def test_service_type_built_like_a_message() -> None:
    with pytest.raises(TypeError, match=r"AddTwoInts is a service type.*AddTwoInts.Request"):
        AddTwoInts(a=1)  # type: ignore[call-arg]
    with pytest.raises(TypeError, match=r"Fibonacci is an action type.*Fibonacci.Goal"):
        Fibonacci(order=3)  # type: ignore[call-arg]


async def test_publisher_types() -> None:
    async with Context() as ctx, Node("types", context=ctx) as node:
        by_name = node.create_publisher("std_msgs/msg/String", "chatter")  # type: ignore[arg-type, var-annotated]
        assert by_name.msg_type is String
        with pytest.raises(TypeError, match=r"service type: use AddTwoInts.Request or"):
            node.create_publisher(AddTwoInts, "chatter")  # type: ignore[arg-type]
        with pytest.raises(TypeError, match=r"action type: use Fibonacci.Goal"):
            node.create_subscription(Fibonacci, "chatter")  # type: ignore[arg-type]
        with pytest.raises(TypeError, match=r"needs a message class such as String"):
            node.create_subscription(int, "chatter")  # type: ignore[arg-type]


async def test_parameter_error_names_the_parameter_once() -> None:
    async with Context() as ctx, Node("params", context=ctx) as node:
        node.declare_parameter("speed", 1.0, range=(0.0, 2.0))
        with pytest.raises(ParameterError) as caught:
            node.set_parameter("speed", 5.0)
        assert str(caught.value).count("speed") == 1
        assert "outside the range" in str(caught.value)


async def test_goal_rejected_carries_the_accept_reason() -> None:
    async def execute(goal: Any) -> Any:
        yield Fibonacci.Result()

    async with Context() as ctx, Node("server", context=ctx) as node:
        node.create_action_server(
            Fibonacci, "fibonacci", execute, accept=lambda goal: (goal.order < 10, "too long")
        )
        client = node.create_action_client(Fibonacci, "fibonacci")
        with pytest.raises(GoalRejected) as caught:
            await client.send_goal(Fibonacci.Goal(order=50), timeout=5)
        assert caught.value.reason == "too long"
        assert str(caught.value).endswith(": too long")
