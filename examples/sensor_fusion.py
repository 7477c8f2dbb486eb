"""Sensor fusion: [camera] -> /image and [lidar] -> /scan -> [fusion] -> /fused_data.

Fusion pairs each image with the scan closest in time (``approximate_time``) and publishes a
summary: the image's mean brightness and the nearest obstacle.

    python examples/sensor_fusion.py --count 4
"""

from __future__ import annotations

import anyio
import numpy as np
from _example import context, parser

from aiorobo import Context, Node
from aiorobo.filters import approximate_time
from interfaces.sensor_msgs.msg import Image, LaserScan
from interfaces.std_msgs.msg import Header, String


def sensors(ctx: Context, rate: float) -> Node:
    node = Node("sensors", context=ctx)
    rng = np.random.default_rng(7)

    @node.task()
    async def publish() -> None:
        image_pub = node.create_publisher(Image, "/image")
        scan_pub = node.create_publisher(LaserScan, "/scan")
        async for n in node.rate(rate):
            header = Header(stamp=node.clock.now(), frame_id="base_link")
            pixels = np.full(16, 10 * n, dtype=np.uint8)
            await image_pub.publish(
                Image(header=header, width=4, height=4, encoding="mono8", step=4, data=pixels)
            )
            await anyio.sleep(0.002)  # the lidar is a little later than the camera
            ranges = rng.uniform(0.5, 5.0, 36).astype(np.float32)
            scan_header = Header(stamp=node.clock.now(), frame_id="base_link")
            await scan_pub.publish(LaserScan(header=scan_header, ranges=ranges))

    return node


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=4)
    p.add_argument("--rate", type=float, default=20.0)
    args = p.parse_args()
    async with context(args) as ctx:  # noqa: SIM117 - the nodes need the context
        async with Node("fusion", context=ctx) as fusion, sensors(ctx, args.rate):
            images = fusion.create_subscription(Image, "/image")
            scans = fusion.create_subscription(LaserScan, "/scan")
            fused_pub = fusion.create_publisher(String, "/fused_data")
            fused = 0
            async for image, scan in approximate_time(images, scans, slop=0.02):
                brightness = float(np.frombuffer(image.data, dtype=np.uint8).mean())
                summary = f"brightness {brightness:.0f}, nearest obstacle {scan.ranges.min():.2f} m"
                await fused_pub.publish(String(data=summary))
                fusion.logger.info("fused: %s", summary)
                fused += 1
                if fused == args.count:
                    break


if __name__ == "__main__":
    anyio.run(main)
