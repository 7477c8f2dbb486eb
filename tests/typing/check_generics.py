"""Static typing of the public API, checked by mypy (not run): ``typing.assert_type`` fails the
type check when an inferred type differs. Clients infer their service's types, action goal
handles their action's Feedback and Result, and the nested names of generated types
(``AddTwoInts.Response``) are types in annotations too."""

from __future__ import annotations

from typing import assert_type

from aiorobo import ActionClient, Client, ClientGoalHandle, Node, Publisher, Subscription
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String


async def services(node: Node) -> None:
    client = node.create_client(AddTwoInts, "add_two_ints")
    assert_type(client, Client[AddTwoInts])
    response = await client.call(AddTwoInts.Request(a=2, b=3), timeout=1.0)
    assert_type(response, AddTwoInts.Response)
    assert_type(response.sum, int)


async def declared_client(client: Client[AddTwoInts]) -> None:
    assert_type(await client.call(AddTwoInts.Request(a=1, b=2)), AddTwoInts.Response)


async def actions(node: Node) -> None:
    action = node.create_action_client(Fibonacci, "fibonacci")
    assert_type(action, ActionClient[Fibonacci])
    async with action.send_goal(Fibonacci.Goal(order=5)) as goal:
        assert_type(goal, ClientGoalHandle[Fibonacci.Feedback, Fibonacci.Result])
        async for feedback in goal:
            assert_type(feedback, Fibonacci.Feedback)
        assert_type(await goal.result(), Fibonacci.Result)
    handle = await action.send_goal(Fibonacci.Goal(order=3))
    assert_type(await handle.result(), Fibonacci.Result)


async def topics(node: Node) -> None:
    pub = node.create_publisher(String, "chatter")
    assert_type(pub, Publisher[String])
    sub = node.create_subscription(String, "chatter")
    assert_type(sub, Subscription[String])
    assert_type(await sub.receive(), String)
    async for msg in sub:
        assert_type(msg, String)


def annotations_with_nested_names(response: AddTwoInts.Response, goal: Fibonacci.Goal) -> int:
    return response.sum + goal.order
