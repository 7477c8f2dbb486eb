"""A managed camera driver, brought up by a lifecycle manager from a launch file.

The camera opens its device in ``on_configure``, publishes frames only while it is Active,
and releases the device in ``on_cleanup`` (or ``on_shutdown``). ``lifecycle_camera.launch.yaml``
starts it with a viewer and a ``lifecycle:`` section: the manager configures and activates
it; on Ctrl-C it deactivates, cleans up and shuts it down before the nodes stop. Here the
viewer presses "Ctrl-C" itself after a few frames.

    python examples/lifecycle_camera.py --frames 3
    aiorobo launch examples/lifecycle_camera.launch.yaml      # the same, until Ctrl-C
    aiorobo lifecycle get /camera                             # from another terminal (zenoh)
"""

from __future__ import annotations

import dataclasses
import os
import signal
from collections.abc import AsyncIterator
from typing import Any

import anyio
from _example import HERE, context, parser

import aiorobo
from aiorobo import Node
from aiorobo.lifecycle import LifecycleNode
from aiorobo.tools.launch import parse_launch, run_launch
from interfaces.sensor_msgs.msg import Image

LAUNCH_FILE = HERE / "lifecycle_camera.launch.yaml"


class FakeCamera:
    """Stands in for a real device: opened, read frame by frame, closed."""

    def __init__(self, device: str) -> None:
        self.device = device
        self.frames = 0

    def read(self) -> bytes:
        self.frames += 1
        return bytes((self.frames * 10 + i) % 256 for i in range(16))  # a 4x4 mono8 frame

    def close(self) -> None:
        self.frames = 0


def camera(args: list[str] | None = None) -> LifecycleNode:
    node = LifecycleNode("camera", args=args)
    device_name = node.declare_parameter("device", "/dev/video0")
    rate = node.declare_parameter("rate", 10.0)
    device: FakeCamera | None = None

    @node.on_configure
    async def open_device() -> None:
        nonlocal device
        if not device_name.startswith("/dev/"):
            raise aiorobo.TransitionFailed(f"no such device: {device_name}")
        device = FakeCamera(device_name)
        node.logger.info("opened fake camera %s", device_name)

    @node.on_cleanup
    async def release() -> None:
        nonlocal device
        if device is not None:
            device.close()
            device = None
            node.logger.info("released %s", device_name)

    node.on_shutdown(release)

    @node.publisher(Image, "image_raw", qos=aiorobo.QoS.sensor_data())
    async def frames() -> AsyncIterator[Image]:  # runs only while the node is Active
        async for _ in node.rate(rate):
            if device is None:  # released by a shutdown that came while this tick was due
                continue
            yield Image(height=4, width=4, encoding="mono8", step=4, data=device.read())

    return node


def viewer(args: list[str] | None = None) -> Node:
    node = Node("viewer", args=args)
    wanted = node.declare_parameter("frames", 3)

    @node.subscription(Image, "image_raw", qos=aiorobo.QoS.sensor_data())
    async def show(images: Any) -> None:
        count = 0
        async for image in images:
            mean = sum(int(b) for b in image.data) / max(1, len(image.data))
            node.logger.info(
                "frame %d: %dx%d %s (mean %.1f)",
                count,
                image.width,
                image.height,
                image.encoding,
                mean,
            )
            count += 1
            if count == wanted:
                node.logger.info("seen %d frames: stopping, as Ctrl-C would", count)
                os.kill(os.getpid(), signal.SIGINT)

    return node


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--frames", type=int, default=3)
    args = p.parse_args()
    launch = parse_launch(LAUNCH_FILE)
    entries = tuple(
        dataclasses.replace(e, parameters={**e.parameters, "frames": args.frames})
        if e.target.endswith(":viewer")
        else e
        for e in launch.nodes
    )
    report = await run_launch(dataclasses.replace(launch, nodes=entries), context=context(args))
    if report.crashes:
        raise SystemExit(f"launch failed: {report.crashes}")


if __name__ == "__main__":
    anyio.run(main)
