"""Nodes that the CLI tests run: a talker, a listener that prints, a crasher, servers."""

from __future__ import annotations

import anyio

from aiorobo import Node


def talker(args: list[str] | None = None) -> Node:
    """Publishes ``Hello N`` on ``chatter`` at the ``rate`` parameter (Hz)."""
    from interfaces.std_msgs.msg import String

    node = Node("talker", args=args)
    rate = node.declare_parameter("rate", 20.0)
    prefix = node.declare_parameter("prefix", "Hello")

    @node.publisher(String, "chatter")
    async def chatter():  # type: ignore[no-untyped-def]
        async for n in node.rate(rate):
            yield String(data=f"{prefix} {n}")

    return node


def listener() -> Node:
    """Prints every message it hears on ``chatter``."""
    from interfaces.std_msgs.msg import String

    node = Node("listener")

    @node.subscription(String, "chatter")
    async def listen(messages):  # type: ignore[no-untyped-def]
        async for msg in messages:
            print(f"{node.fqn} heard {msg.data}", flush=True)

    return node


def crasher() -> Node:
    """Fails shortly after it starts (to test crash reports and respawn)."""
    node = Node("crasher")

    @node.task()
    async def fail() -> None:
        await anyio.sleep(0.05)
        print("crasher: about to fail", flush=True)
        raise RuntimeError("boom")

    return node


def servers() -> Node:
    """Serves add_two_ints and the fibonacci action, publishes a stamped point on ``point``;
    declares a few parameters."""
    from interfaces.action_tutorials_interfaces.action import Fibonacci
    from interfaces.example_interfaces.srv import AddTwoInts
    from interfaces.geometry_msgs.msg import PointStamped

    node = Node("servers")
    node.declare_parameter("gain", 1.5, description="a gain", range=(0.0, 10.0))
    node.declare_parameter("label", "robot")

    @node.publisher(PointStamped, "point")
    async def point():  # type: ignore[no-untyped-def]
        async for _ in node.rate(20.0):
            yield PointStamped(header={"stamp": node.clock.now(), "frame_id": "map"})  # type: ignore[arg-type]

    @node.service(AddTwoInts, "add_two_ints")
    async def add(request):  # type: ignore[no-untyped-def]
        return AddTwoInts.Response(sum=request.a + request.b)

    @node.action(Fibonacci, "fibonacci")
    async def fibonacci(goal):  # type: ignore[no-untyped-def]
        seq = [0, 1]
        for i in range(1, goal.order):
            seq.append(seq[i] + seq[i - 1])
            yield Fibonacci.Feedback(partial_sequence=seq)
            await anyio.sleep(0.02)
        yield Fibonacci.Result(sequence=seq)

    return node


def pair(args: list[str] | None = None) -> list[Node]:
    """A listener and a talker (one target giving two nodes)."""
    return [listener(), talker(args)]
