"""The main demo: a talker, a listener, a service and an action on the in-memory transport.

It prints what happens and ends by itself (``aiorobo demo``).
"""

from __future__ import annotations

from collections.abc import Callable

import anyio

from aiorobo import Context, Node

__all__ = ["run_demo"]


async def run_demo(
    count: int = 5, rate_hz: float = 10.0, echo: Callable[[str], None] = print
) -> None:
    """Run the demo nodes until the listener has heard ``count`` messages."""
    from interfaces.action_tutorials_interfaces.action import Fibonacci
    from interfaces.example_interfaces.srv import AddTwoInts
    from interfaces.std_msgs.msg import String

    async with Context(transport="memory") as ctx:
        talker = Node("talker", namespace="/demo", context=ctx)
        listener = Node("listener", namespace="/demo", context=ctx)
        heard = anyio.Event()

        @talker.publisher(String, "chatter", qos=10)
        async def chatter():  # type: ignore[no-untyped-def]
            async for n in talker.rate(rate_hz):
                msg = String(data=f"Hello {n}")
                echo(f"[talker]   publishing: {msg.data!r}")
                yield msg

        @listener.subscription(String, "chatter")
        async def listen(messages):  # type: ignore[no-untyped-def]
            received = 0
            async for msg in messages:
                received += 1
                echo(f"[listener] heard:      {msg.data!r}")
                if received == count:
                    heard.set()

        @listener.service(AddTwoInts, "add_two_ints")
        async def add(request):  # type: ignore[no-untyped-def]
            echo(f"[server]   add_two_ints({request.a}, {request.b})")
            return AddTwoInts.Response(sum=request.a + request.b)

        @listener.action(Fibonacci, "fibonacci")
        async def fibonacci(goal):  # type: ignore[no-untyped-def]
            seq = [0, 1]
            for i in range(1, goal.order):
                seq.append(seq[i] + seq[i - 1])
                yield Fibonacci.Feedback(partial_sequence=seq)
                await anyio.sleep(0.01)
            yield Fibonacci.Result(sequence=seq)

        async with listener, talker:
            with anyio.fail_after(30):
                await heard.wait()
                client = talker.create_client(AddTwoInts, "add_two_ints")
                response = await client.call(AddTwoInts.Request(a=2, b=3), timeout=5.0)
                echo(f"[client]   2 + 3 = {response.sum}")
                action = talker.create_action_client(Fibonacci, "fibonacci")
                async with action.send_goal(Fibonacci.Goal(order=5)) as goal:
                    async for feedback in goal:
                        echo(f"[client]   feedback: {feedback.partial_sequence.tolist()}")
                    result = await goal.result()
                echo(f"[client]   result:   {result.sequence.tolist()}")
        echo(f"[demo]     done: {count} messages, one service call, one action goal")
