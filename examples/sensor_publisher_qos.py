"""Publisher with custom QoS (the ROS 2 Topics-Services-Actions chapter's SensorPublisher):
BEST_EFFORT, KEEP_LAST 5 on /scan.

A subscriber with the sensor-data profile (best effort) matches it; a RELIABLE subscriber would
not, and the graph reports the incompatibility, as in ROS 2.

    python examples/sensor_publisher_qos.py --count 5 --rate 10
"""

from __future__ import annotations

import anyio
from _example import context, parser

from aiorobo import History, Node, QoS, Reliability
from interfaces.sensor_msgs.msg import LaserScan

SENSOR_QOS = QoS(reliability=Reliability.BEST_EFFORT, history=History.KEEP_LAST, depth=5)


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=5)
    p.add_argument("--rate", type=float, default=10.0)
    args = p.parse_args()
    async with context(args) as ctx:
        sensor = Node("sensor_publisher", context=ctx)
        monitor = Node("scan_monitor", context=ctx)
        async with sensor, monitor:
            scans = monitor.create_subscription(LaserScan, "/scan", qos=QoS.sensor_data())
            publisher = sensor.create_publisher(LaserScan, "/scan", SENSOR_QOS)
            sensor.logger.info("publishing on %s with %r", publisher.topic, publisher.qos)
            await scans.wait_for_publishers(timeout=5.0)
            async for n in sensor.rate(args.rate):
                scan = LaserScan(
                    angle_min=-1.57,
                    angle_max=1.57,
                    angle_increment=0.785,
                    range_min=0.1,
                    range_max=10.0,
                    ranges=[2.0 + n * 0.1] * 5,
                )
                await publisher.publish(scan)
                msg = await scans.receive()
                monitor.logger.info("scan %d: min range %.2f m", n, float(msg.ranges.min()))
                if n + 1 == args.count:
                    break
            stats = scans.statistics()
            monitor.logger.info("received %d, dropped %d", stats.received, stats.dropped)


if __name__ == "__main__":
    anyio.run(main)
