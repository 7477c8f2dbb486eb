"""Action server and client with feedback (the ROS 2 Topics-Services-Actions chapter's
FibonacciActionServer and FibonacciActionClient).

The server's execute callback is an async generator: each yielded Feedback is published, the
final Result ends the goal SUCCEEDED, and a cancel request arrives as cancellation at the next
``await`` (no ``is_cancel_requested`` polling). The client's chain of futures and callbacks
becomes ``async with client.send_goal(goal) as handle: async for feedback in handle``.

    python examples/fibonacci_action.py --order 10 --period 0.5
"""

from __future__ import annotations

import anyio
from _example import context, parser

from aiorobo import Context, GoalRejected, Node
from interfaces.action_tutorials_interfaces.action import Fibonacci


def fibonacci_server(ctx: Context, period: float) -> Node:
    node = Node("fibonacci_server", context=ctx)

    @node.action(Fibonacci, "fibonacci")
    async def execute_callback(goal):  # type: ignore[no-untyped-def]
        node.logger.info("Executing goal...")
        sequence = [0, 1]
        for i in range(1, goal.order):
            sequence.append(sequence[i] + sequence[i - 1])
            node.logger.info("Feedback: %s", sequence)
            yield Fibonacci.Feedback(partial_sequence=sequence)
            await node.sleep(period)  # simulate work; a cancel lands here
        yield Fibonacci.Result(sequence=sequence)

    return node


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--order", type=int, default=10)
    p.add_argument("--period", type=float, default=0.5, help="seconds of work per step")
    args = p.parse_args()
    async with (
        context(args) as ctx,
        fibonacci_server(ctx, args.period),
        Node("fibonacci_client", context=ctx) as node,
    ):
        node.logger.info("Fibonacci action server ready")
        client = node.create_action_client(Fibonacci, "fibonacci")
        await client.wait_for_server(timeout=5.0)
        try:
            async with client.send_goal(Fibonacci.Goal(order=args.order)) as goal:
                node.logger.info("Goal accepted")
                async for feedback in goal:
                    node.logger.info("Feedback: %s", feedback.partial_sequence.tolist())
                result = await goal.result()
        except GoalRejected:
            node.logger.info("Goal rejected")
            return
        node.logger.info("Result: %s", result.sequence.tolist())


if __name__ == "__main__":
    anyio.run(main)
