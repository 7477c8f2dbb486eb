"""Subscriber with multiple topics (the ROS 2 Topics-Services-Actions chapter's MultiSubscriber):
/scan and /camera/image.

Two subscription handlers keep the latest message of each; fusion runs once both are there.

    python examples/multi_subscriber.py --count 3
"""

from __future__ import annotations

import anyio
from _example import context, parser

from aiorobo import Node
from interfaces.sensor_msgs.msg import Image, LaserScan


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=3, help="fused results before stopping")
    p.add_argument("--rate", type=float, default=20.0)
    args = p.parse_args()
    async with context(args) as ctx:
        node = Node("multi_subscriber", context=ctx)
        sensors = Node("sensors", context=ctx)
        latest: dict[str, object] = {"scan": None, "image": None}
        fused = 0
        done = anyio.Event()

        def process_data() -> None:
            nonlocal fused
            if latest["scan"] is not None and latest["image"] is not None:
                fused += 1
                node.logger.info("Processing fused sensor data (%d)", fused)
                if fused == args.count:
                    done.set()

        @node.subscription(LaserScan, "/scan", qos=10)
        async def lidar_callback(messages):  # type: ignore[no-untyped-def]
            async for msg in messages:
                latest["scan"] = msg
                process_data()

        @node.subscription(Image, "/camera/image", qos=10)
        async def camera_callback(messages):  # type: ignore[no-untyped-def]
            async for msg in messages:
                latest["image"] = msg
                process_data()

        @sensors.publisher(LaserScan, "/scan")
        async def lidar():  # type: ignore[no-untyped-def]
            async for _ in sensors.rate(args.rate):
                yield LaserScan(ranges=[1.0, 2.0, 3.0])

        @sensors.publisher(Image, "/camera/image")
        async def camera():  # type: ignore[no-untyped-def]
            async for _ in sensors.rate(args.rate):
                yield Image(width=4, height=2, encoding="mono8", step=4, data=bytes(8))

        async with node, sensors:
            await done.wait()


if __name__ == "__main__":
    anyio.run(main)
