"""Service server with validation (the ROS 2 Topics-Services-Actions chapter's MotorControlServer,
std_srvs/SetBool).

python examples/motor_control_server.py
"""

from __future__ import annotations

import anyio
from _example import context, parser

from aiorobo import Node
from interfaces.std_srvs.srv import SetBool


def motor_control(node: Node) -> None:
    motors_enabled = False

    @node.service(SetBool, "enable_motors")
    async def enable_callback(request):  # type: ignore[no-untyped-def]
        nonlocal motors_enabled
        state = "enabled" if request.data else "disabled"
        if request.data == motors_enabled:  # validate the request
            return SetBool.Response(success=True, message=f"Motors already {state}")
        try:
            motors_enabled = request.data  # simulate motor control
        except Exception as e:
            message = f"Failed to control motors: {e}"
            node.logger.error(message)
            return SetBool.Response(success=False, message=message)
        message = f"Motors {state} successfully"
        node.logger.info(message)
        return SetBool.Response(success=True, message=message)


async def main() -> None:
    args = parser(__doc__).parse_args()
    async with context(args) as ctx:
        server = Node("motor_control", context=ctx)
        motor_control(server)
        async with server, Node("operator", context=ctx) as operator:
            client = operator.create_client(SetBool, "enable_motors")
            for wanted in (True, True, False):
                response = await client.call(SetBool.Request(data=wanted), timeout=2.0)
                operator.logger.info(
                    "enable=%s -> %s: %s", wanted, response.success, response.message
                )


if __name__ == "__main__":
    anyio.run(main)
