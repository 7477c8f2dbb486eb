"""Basic publisher and subscriber (the ROS 2 Topics-Services-Actions chapter's StringPublisher /
StringSubscriber).

rclpy's timer callback becomes an async generator (each yield is published) and the
subscription callback a loop over the message stream.

    python examples/string_pubsub.py --count 5 --rate 1
"""

from __future__ import annotations

import anyio
from _example import context, parser

from aiorobo import Context, Node
from interfaces.std_msgs.msg import String


def string_publisher(ctx: Context, rate: float) -> Node:
    node = Node("string_publisher", context=ctx)

    @node.publisher(String, "chatter", qos=10)
    async def publish_message():  # type: ignore[no-untyped-def]
        async for counter in node.rate(rate):
            msg = String(data=f"Hello ROS 2! Count: {counter}")
            node.logger.info('Published: "%s"', msg.data)
            yield msg

    return node


def string_subscriber(ctx: Context, count: int, done: anyio.Event) -> Node:
    node = Node("string_subscriber", context=ctx)

    @node.subscription(String, "chatter", qos=10)
    async def listener_callback(messages):  # type: ignore[no-untyped-def]
        received = 0
        async for msg in messages:
            node.logger.info('Received: "%s"', msg.data)
            received += 1
            if received == count:
                done.set()

    return node


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=5, help="stop after this many messages")
    p.add_argument("--rate", type=float, default=1.0, help="publish rate in Hz")
    args = p.parse_args()
    done = anyio.Event()
    async with context(args) as ctx:  # noqa: SIM117 - the nodes need the context
        async with string_subscriber(ctx, args.count, done), string_publisher(ctx, args.rate):
            await done.wait()


if __name__ == "__main__":
    anyio.run(main)
