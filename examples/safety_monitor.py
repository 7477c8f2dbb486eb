"""Safety monitor (the ROS 2 Topics-Services-Actions chapter's SafetyMonitor): watch /scan and call
the /emergency_stop service (std_srvs/SetBool) when an obstacle comes closer than 30 cm.

The ROS 2 Topics-Services-Actions chapter's ``call_async`` from a callback is fire-and-forget; here
the call is awaited with a timeout, so a missing or failing e-stop server is noticed and logged.

    python examples/safety_monitor.py
"""

from __future__ import annotations

import anyio
from _example import context, parser

from aiorobo import AioroboError, Node
from interfaces.sensor_msgs.msg import LaserScan
from interfaces.std_srvs.srv import SetBool

THRESHOLD = 0.3  # metres


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--rate", type=float, default=20.0)
    args = p.parse_args()
    async with context(args) as ctx:
        monitor = Node("safety_monitor", context=ctx)
        base = Node("base", context=ctx)
        stopped = anyio.Event()

        @base.service(SetBool, "/emergency_stop")
        async def emergency_stop(request):  # type: ignore[no-untyped-def]
            base.logger.warning("EMERGENCY STOP %s", "engaged" if request.data else "released")
            stopped.set()
            return SetBool.Response(success=True, message="stopped")

        @monitor.subscription(LaserScan, "/scan", qos=10)
        async def scan_callback(scans):  # type: ignore[no-untyped-def]
            estop_client = monitor.create_client(SetBool, "/emergency_stop")
            async for scan_msg in scans:
                min_distance = float(scan_msg.ranges.min())
                monitor.logger.info("nearest obstacle %.2f m", min_distance)
                if min_distance < THRESHOLD:
                    monitor.logger.warning("COLLISION WARNING!")
                    try:
                        await estop_client.call(SetBool.Request(data=True), timeout=1.0)
                    except AioroboError as exc:
                        monitor.logger.error("emergency stop failed: %s", exc)

        async with base, monitor, Node("lidar", context=ctx) as lidar:
            pub = lidar.create_publisher(LaserScan, "/scan")
            distance = 1.0
            async for _ in lidar.rate(args.rate):  # the robot drives towards a wall
                await pub.publish(LaserScan(ranges=[distance, distance + 0.5, 3.0]))
                distance -= 0.2
                if stopped.is_set():
                    break


if __name__ == "__main__":
    anyio.run(main)
