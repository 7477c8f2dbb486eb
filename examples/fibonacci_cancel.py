"""Canceling a goal (the ROS 2 Topics-Services-Actions chapter's CancellableClient): cancel
after 2 s.

Two ways: ``await handle.cancel()`` (explicit, returns the CancelGoal response), or simply
leaving the ``async with`` block / cancelling the task (``anyio.move_on_after``), which cancels
the goal on the server and waits for its confirmation.

    python examples/fibonacci_cancel.py --cancel-after 2.0
"""

from __future__ import annotations

import anyio
from _example import context, parser
from fibonacci_action import fibonacci_server

from aiorobo import GoalCanceled, Node
from interfaces.action_tutorials_interfaces.action import Fibonacci


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--cancel-after", type=float, default=2.0)
    p.add_argument("--period", type=float, default=0.5)
    args = p.parse_args()
    async with context(args) as ctx:
        server = fibonacci_server(ctx, args.period)
        async with server, Node("cancellable_client", context=ctx) as node:
            client = node.create_action_client(Fibonacci, "fibonacci")
            await client.wait_for_server(timeout=5.0)

            # 1. explicit: cancel_goal_async() + done callback -> await handle.cancel()
            goal = await client.send_goal(Fibonacci.Goal(order=100))
            await anyio.sleep(args.cancel_after)
            node.logger.info("Canceling goal")
            response = await goal.cancel()
            if response.goals_canceling:
                node.logger.info("Goal successfully canceled")
            else:
                node.logger.info("Goal failed to cancel")
            try:
                await goal.result()
            except GoalCanceled:
                node.logger.info("final status: %s", goal.status.name)

            # 2. structured: leaving the block cancels the goal
            with anyio.move_on_after(args.cancel_after):
                async with client.send_goal(Fibonacci.Goal(order=100)) as goal:
                    async for feedback in goal:
                        node.logger.info("Feedback: %d numbers", len(feedback.partial_sequence))
            node.logger.info("second goal: %s", goal.status.name)


if __name__ == "__main__":
    anyio.run(main)
