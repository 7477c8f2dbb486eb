"""tf: a robot broadcasts odom -> base_link at 50 Hz and a static base_link -> laser; a consumer
transforms each laser scan's points into odom at the scan's stamp, waiting for the transform.

The robot publishes each scan *before* the odometry of that instant, so the consumer's lookup
has to wait for the transform that completes the chain: ``await buffer.transform(...)``
returns as soon as it arrives (no polling, no spin thread).

    python examples/tf_laser.py --count 3
"""

from __future__ import annotations

import math

import anyio
import numpy as np
from _example import context, parser

from aiorobo import Node, QoS
from aiorobo.tf import StaticTransformBroadcaster, TransformBroadcaster, buffer_for
from interfaces.geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from interfaces.sensor_msgs.msg import LaserScan
from interfaces.std_msgs.msg import Header

SPEED = 0.5  # m/s along odom's x


def stamped(parent: str, child: str, stamp: object, x: float, z: float = 0.0) -> TransformStamped:
    return TransformStamped(
        header=Header(stamp=stamp, frame_id=parent),
        child_frame_id=child,
        transform=Transform(translation=Vector3(x=x, z=z), rotation=Quaternion()),
    )


def scan_points(scan: LaserScan) -> np.ndarray:
    """The scan's returns as (N, 3) points in the laser frame."""
    angles = scan.angle_min + scan.angle_increment * np.arange(len(scan.ranges))
    ranges = np.asarray(scan.ranges)
    return np.stack([ranges * np.cos(angles), ranges * np.sin(angles), np.zeros_like(ranges)], 1)


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=5, help="scans to transform")
    p.add_argument("--rate", type=float, default=50.0, help="odometry rate (Hz)")
    args = p.parse_args()
    async with context(args) as ctx:
        robot = Node("robot", context=ctx)
        consumer = Node("consumer", context=ctx)
        buffer = buffer_for(consumer)  # a Buffer filled by a TransformListener on /tf, /tf_static
        async with robot, consumer, anyio.create_task_group() as tg:
            await StaticTransformBroadcaster(robot).send_transform(
                stamped("base_link", "laser", robot.clock.now(), x=0.2, z=0.1)
            )
            odometry = TransformBroadcaster(robot)
            scans_out = robot.create_publisher(LaserScan, "/scan", QoS.sensor_data())
            scans_in = consumer.create_subscription(LaserScan, "/scan", QoS.sensor_data())
            await scans_in.wait_for_publishers(timeout=5.0)

            async def drive() -> None:
                async for n in robot.rate(args.rate):
                    now = robot.clock.now()
                    if n % 10 == 0:  # a scan at 5 Hz: 5 returns, 2 m straight ahead in the middle
                        await scans_out.publish(
                            LaserScan(
                                header=Header(stamp=now, frame_id="laser"),
                                angle_min=-math.pi / 2,
                                angle_max=math.pi / 2,
                                angle_increment=math.pi / 4,
                                range_min=0.1,
                                range_max=10.0,
                                ranges=[1.0, 1.5, 2.0, 1.5, 1.0],
                            )
                        )
                    await odometry.send_transform(
                        stamped("odom", "base_link", now, x=n * SPEED / args.rate)
                    )

            async def consume() -> None:
                for i in range(args.count):
                    scan = await scans_in.receive()
                    points = await buffer.transform(
                        scan_points(scan),
                        "odom",
                        frame="laser",
                        stamp=scan.header.stamp,
                        timeout=1.0,
                    )
                    ahead = points[2]
                    consumer.logger.info(
                        "scan %d: %d points in odom, the one ahead at x=%.2f y=%.2f",
                        i,
                        len(points),
                        ahead[0],
                        ahead[1],
                    )
                tg.cancel_scope.cancel()

            tg.start_soon(drive)
            tg.start_soon(consume)


if __name__ == "__main__":
    anyio.run(main)
