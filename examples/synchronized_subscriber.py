"""Message synchronization (the ROS 2 Topics-Services-Actions chapter's SynchronizedSubscriber):
image + camera_info paired by ApproximateTime with a 0.1 s slop.

``approximate_time(...)`` replaces ``ApproximateTimeSynchronizer`` + ``registerCallback``: it
is an async iterator of ``(image, info)`` pairs.

    python examples/synchronized_subscriber.py --count 5
"""

from __future__ import annotations

import anyio
from _example import context, parser

from aiorobo import Node
from aiorobo.filters import approximate_time
from interfaces.sensor_msgs.msg import CameraInfo, Image
from interfaces.std_msgs.msg import Header


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=5)
    p.add_argument("--rate", type=float, default=20.0)
    args = p.parse_args()
    async with context(args) as ctx:
        camera = Node("camera", context=ctx)
        node = Node("synchronized_subscriber", context=ctx)

        @camera.task()
        async def publish() -> None:
            image_pub = camera.create_publisher(Image, "/camera/image")
            info_pub = camera.create_publisher(CameraInfo, "/camera/camera_info")
            async for _ in camera.rate(args.rate):
                now = camera.clock.now()
                header = Header(stamp=now, frame_id="camera")
                await image_pub.publish(Image(header=header, width=640, height=480))
                await info_pub.publish(CameraInfo(header=header, width=640, height=480))

        async with node, camera:
            image_sub = node.create_subscription(Image, "/camera/image")
            info_sub = node.create_subscription(CameraInfo, "/camera/camera_info")
            pairs = 0
            async for image_msg, info_msg in approximate_time(
                image_sub, info_sub, queue_size=10, slop=0.1
            ):
                pairs += 1
                skew = abs(
                    image_msg.header.stamp.to_nanoseconds() - info_msg.header.stamp.to_nanoseconds()
                )
                node.logger.info("Received synchronized messages (skew %d ns)", skew)
                if pairs == args.count:
                    break


if __name__ == "__main__":
    anyio.run(main)
