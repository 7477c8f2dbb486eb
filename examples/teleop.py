"""Robot teleoperation (the ROS 2 Topics-Services-Actions chapter's Teleop): /joy (sensor_msgs/Joy)
-> /cmd_vel (geometry_msgs/Twist). A simulated joystick sweeps its axes.

    python examples/teleop.py --count 5
"""

from __future__ import annotations

import math

import anyio
from _example import context, parser

from aiorobo import Node
from interfaces.geometry_msgs.msg import Twist
from interfaces.sensor_msgs.msg import Joy


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=5)
    p.add_argument("--rate", type=float, default=20.0)
    args = p.parse_args()
    async with context(args) as ctx:
        teleop = Node("teleop", context=ctx)

        @teleop.subscription(Joy, "/joy", qos=10)
        async def joy_callback(joys):  # type: ignore[no-untyped-def]
            cmd_pub = teleop.create_publisher(Twist, "/cmd_vel", 10)
            async for joy_msg in joys:
                cmd = Twist()
                cmd.linear.x = float(joy_msg.axes[1]) * 0.5  # forward/backward
                cmd.angular.z = float(joy_msg.axes[0]) * 1.0  # left/right
                await cmd_pub.publish(cmd)

        async with (
            teleop,
            Node("joystick", context=ctx) as joystick,
            Node("base", context=ctx) as base,
        ):
            joy_pub = joystick.create_publisher(Joy, "/joy")
            cmds = base.create_subscription(Twist, "/cmd_vel")
            await cmds.wait_for_publishers(timeout=5.0)
            async for n in joystick.rate(args.rate):
                phase = n * math.pi / 4
                await joy_pub.publish(Joy(axes=[math.sin(phase), math.cos(phase)], buttons=[0]))
                cmd = await cmds.receive()
                base.logger.info(
                    "cmd_vel: linear.x=%+.2f angular.z=%+.2f", cmd.linear.x, cmd.angular.z
                )
                if n + 1 == args.count:
                    break


if __name__ == "__main__":
    anyio.run(main)
