"""Pipeline processing: [camera] -> /image -> [detector] -> /detections -> [tracker] ->
/tracked_objects (the ROS 2 Topics-Services-Actions chapter's PipelineNode, one node per stage).

Each stage is a subscription handler that publishes its output; detections are
``geometry_msgs/PoseArray`` (one pose per detected blob).

    python examples/pipeline.py --count 5
"""

from __future__ import annotations

import anyio
import numpy as np
from _example import context, parser

from aiorobo import Context, Node
from interfaces.geometry_msgs.msg import Pose, PoseArray
from interfaces.sensor_msgs.msg import Image

WIDTH, HEIGHT = 32, 8


def camera(ctx: Context, rate: float) -> Node:
    node = Node("camera", context=ctx)

    @node.publisher(Image, "/image")
    async def capture():  # type: ignore[no-untyped-def]
        async for n in node.rate(rate):
            pixels = np.zeros((HEIGHT, WIDTH), dtype=np.uint8)
            pixels[:, n % WIDTH] = 255  # a bright bar moving right
            yield Image(
                width=WIDTH, height=HEIGHT, encoding="mono8", step=WIDTH, data=pixels.tobytes()
            )

    return node


def detector(ctx: Context) -> Node:
    node = Node("detector", context=ctx)

    @node.subscription(Image, "/image", qos=10)
    async def process(images):  # type: ignore[no-untyped-def]
        pub = node.create_publisher(PoseArray, "/detections", 10)
        async for image_msg in images:
            pixels = np.frombuffer(image_msg.data, dtype=np.uint8).reshape(HEIGHT, WIDTH)
            columns = np.flatnonzero(pixels.max(axis=0) > 128)
            detections = PoseArray(header=image_msg.header)
            detections.poses = [Pose() for _ in columns]
            for pose, column in zip(detections.poses, columns, strict=True):
                pose.position.x = float(column)
            await pub.publish(detections)

    return node


def tracker(ctx: Context, count: int, done: anyio.Event) -> Node:
    node = Node("tracker", context=ctx)

    @node.subscription(PoseArray, "/detections", qos=10)
    async def track(detections):  # type: ignore[no-untyped-def]
        pub = node.create_publisher(PoseArray, "/tracked_objects", 10)
        previous = None
        tracked = 0
        async for msg in detections:
            if msg.poses:
                x = msg.poses[0].position.x
                velocity = None if previous is None else x - previous
                previous = x
                node.logger.info("object at x=%.0f px, velocity %s px/frame", x, velocity)
                await pub.publish(msg)
                tracked += 1
                if tracked == count:
                    done.set()

    return node


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=5)
    p.add_argument("--rate", type=float, default=20.0)
    args = p.parse_args()
    done = anyio.Event()
    async with context(args) as ctx:  # noqa: SIM117 - the nodes need the context
        async with tracker(ctx, args.count, done), detector(ctx), camera(ctx, args.rate):
            await done.wait()


if __name__ == "__main__":
    anyio.run(main)
