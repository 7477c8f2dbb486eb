"""Using custom interfaces (the ROS 2 Topics-Services-Actions chapter's RobotStatusPublisher):
RobotStatus and SetMode from examples/my_robot_interfaces, loaded at runtime with
``aiorobo.load_interfaces`` (no build step; ``aiorobo interface generate`` writes them as a Python
package instead).

    python examples/robot_status_publisher.py --count 3 --rate 1
"""

from __future__ import annotations

import anyio
from _example import context, load_my_robot_interfaces, parser

from aiorobo import Node

interfaces = load_my_robot_interfaces()
RobotStatus = interfaces["my_robot_interfaces/msg/RobotStatus"]
SetMode = interfaces["my_robot_interfaces/srv/SetMode"]
MODES = ("idle", "manual", "autonomous")


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=3)
    p.add_argument("--rate", type=float, default=1.0)
    args = p.parse_args()
    async with context(args) as ctx:
        node = Node("status_publisher", context=ctx)
        mode = "idle"

        @node.publisher(RobotStatus, "robot_status", qos=10)
        async def publish_status():  # type: ignore[no-untyped-def]
            async for n in node.rate(args.rate):
                msg = RobotStatus()
                msg.robot_name = "Robot_01"
                msg.battery_level = 85.5 - n
                msg.temperature = 45.2
                msg.motors_enabled = mode != "idle"
                yield msg

        @node.service(SetMode, "set_mode")
        async def set_mode(request):  # type: ignore[no-untyped-def]
            nonlocal mode
            if request.mode not in MODES:
                return SetMode.Response(success=False, message=f"unknown mode {request.mode!r}")
            mode = request.mode
            return SetMode.Response(success=True, message=f"mode is {mode}")

        async with node, Node("dashboard", context=ctx) as dashboard:
            client = dashboard.create_client(SetMode, "set_mode")
            for wanted in ("autonomous", "flying"):
                response = await client.call(SetMode.Request(mode=wanted), timeout=2.0)
                dashboard.logger.info("set_mode(%s): %s", wanted, response.message)
            async with dashboard.create_subscription(RobotStatus, "robot_status") as statuses:
                for _ in range(args.count):
                    print(repr(await statuses.receive()), flush=True)


if __name__ == "__main__":
    anyio.run(main)
