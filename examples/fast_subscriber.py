"""Latency optimization (the ROS 2 Topics-Services-Actions chapter's FastSubscriber): the
subscription handler only queues each scan; a worker does the heavy processing in a thread
(``anyio.to_thread.run_sync``), so the event loop stays responsive.

The hand-off queue is bounded: when the worker falls behind, new scans are dropped and counted
instead of piling up (the subscription's own QoS depth does the same one step earlier).

    python examples/fast_subscriber.py --count 20 --queue 2
"""

from __future__ import annotations

import anyio
import numpy as np
from _example import context, parser

from aiorobo import Node
from interfaces.sensor_msgs.msg import LaserScan


def heavy_processing(ranges: np.ndarray, passes: int) -> float:
    """CPU-heavy work (runs in a worker thread): a smoothed minimum over many passes."""
    smoothed = ranges.astype(np.float64)
    for _ in range(passes):
        smoothed = np.convolve(smoothed, np.ones(5) / 5, mode="same")
    return float(smoothed.min())


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--count", type=int, default=20, help="scans to publish")
    p.add_argument("--rate", type=float, default=200.0)
    p.add_argument("--queue", type=int, default=2, help="the hand-off queue's size")
    p.add_argument("--work", type=int, default=3000, help="passes of the heavy processing")
    args = p.parse_args()
    async with context(args) as ctx:
        node = Node("fast_subscriber", context=ctx)
        lidar = Node("lidar", context=ctx)
        send, receive = anyio.create_memory_object_stream[LaserScan](args.queue)
        stats = {"queued": 0, "dropped": 0, "processed": 0}

        @node.subscription(LaserScan, "/scan", qos=10)
        async def callback(scans):  # type: ignore[no-untyped-def]
            async for msg in scans:  # quick: just queue the message
                try:
                    send.send_nowait(msg)
                    stats["queued"] += 1
                except anyio.WouldBlock:
                    stats["dropped"] += 1

        @node.task()
        async def process_loop() -> None:
            async for msg in receive:
                nearest = await anyio.to_thread.run_sync(heavy_processing, msg.ranges, args.work)
                stats["processed"] += 1
                node.logger.info("processed scan: nearest %.2f m", nearest)

        async with node, lidar:
            pub = lidar.create_publisher(LaserScan, "/scan")
            rng = np.random.default_rng(1)
            async for n in lidar.rate(args.rate):
                await pub.publish(LaserScan(ranges=rng.uniform(0.5, 5.0, 720).astype(np.float32)))
                if n + 1 == args.count:
                    break
            with anyio.fail_after(10):
                while stats["queued"] + stats["dropped"] < args.count or (
                    stats["processed"] < stats["queued"]
                ):
                    await anyio.sleep(0.01)
            node.logger.info(
                "published %d, processed %d, dropped at hand-off %d",
                args.count,
                stats["processed"],
                stats["dropped"],
            )


if __name__ == "__main__":
    anyio.run(main)
