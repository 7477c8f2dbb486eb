"""Action server with goal policies (the ROS 2 Topics-Services-Actions chapter's
NavigationActionServer), on the chapter's custom Navigate action loaded from
examples/my_robot_interfaces.

``goal_callback`` becomes ``accept=`` (validation), "reject while busy" is the
``policy="reject_while_busy"`` goal policy, ``cancel_callback`` becomes ``cancel=``.

    python examples/navigation_server.py --step 0.1
"""

from __future__ import annotations

import math

import anyio
from _example import context, load_my_robot_interfaces, parser

from aiorobo import GoalRejected, Node
from interfaces.geometry_msgs.msg import PoseStamped

Navigate = load_my_robot_interfaces()["my_robot_interfaces/action/Navigate"]
WORKSPACE = 10.0  # metres: goals outside the square [-10, 10]^2 are invalid


def navigation_server(node: Node, step: float, steps: int) -> None:
    def goal_callback(goal) -> tuple[bool, str]:  # type: ignore[no-untyped-def]
        node.logger.info("Received goal request")
        p = goal.target_pose.pose.position
        if abs(p.x) > WORKSPACE or abs(p.y) > WORKSPACE:
            node.logger.warning("Invalid goal position (%.1f, %.1f)", p.x, p.y)
            return False, "invalid goal position"
        return True, ""

    def cancel_callback(goal) -> bool:  # type: ignore[no-untyped-def]
        node.logger.info("Received cancel request")
        return True

    async def execute_callback(goal):  # type: ignore[no-untyped-def]
        target = goal.target_pose.pose.position
        distance = math.hypot(target.x, target.y)
        for k in range(1, steps + 1):
            current = PoseStamped(header=goal.target_pose.header)  # a new message each step:
            current.pose.position.x = target.x * k / steps  # a published one is read-only
            current.pose.position.y = target.y * k / steps
            remaining = distance * (1 - k / steps)
            yield Navigate.Feedback(
                current_pose=current,
                distance_remaining=remaining,
                estimated_time=(steps - k) * step,
            )
            await node.sleep(step)
        yield Navigate.Result(success=True, total_distance=distance)

    node.create_action_server(
        Navigate,
        "navigate",
        execute_callback,
        accept=goal_callback,
        cancel=cancel_callback,
        policy="reject_while_busy",
    )


def goal_at(x: float, y: float):  # type: ignore[no-untyped-def]
    goal = Navigate.Goal()
    goal.target_pose.header.frame_id = "map"
    goal.target_pose.pose.position.x = x
    goal.target_pose.pose.position.y = y
    return goal


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--step", type=float, default=0.1, help="seconds per navigation step")
    p.add_argument("--steps", type=int, default=10)
    args = p.parse_args()
    async with (
        context(args) as ctx,
        Node("navigation_server", context=ctx) as server,
        Node("navigator", context=ctx) as node,
    ):
        navigation_server(server, args.step, args.steps)
        client = node.create_action_client(Navigate, "navigate")
        await client.wait_for_server(timeout=5.0)
        async with client.send_goal(goal_at(3.0, 4.0)) as goal:
            node.logger.info("goal (3, 4) accepted")
            try:
                await client.send_goal(goal_at(1.0, 1.0))
            except GoalRejected:
                node.logger.info("goal (1, 1) while busy: rejected")
            async for feedback in goal:
                node.logger.info("distance remaining %.2f m", feedback.distance_remaining)
            result = await goal.result()
        node.logger.info(
            "arrived: success=%s, total distance %.1f m", result.success, result.total_distance
        )
        try:
            await client.send_goal(goal_at(50.0, 0.0))
        except GoalRejected:
            node.logger.info("goal (50, 0): rejected")


if __name__ == "__main__":
    anyio.run(main)
