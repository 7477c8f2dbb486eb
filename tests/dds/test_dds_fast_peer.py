"""aiorobo against a C++ peer on Debian's Fast DDS 2.9 (Jazzy's default vendor), built by the
tests and configured loopback-only by an XML profile: String and Image both ways on rt/ topics.
(Services are not tested across vendors: rmw_fastrtps carries the request id outside the
payload, and ROS 2 does not promise cross-vendor service calls.)"""

from __future__ import annotations

import anyio
import numpy as np
import pytest

from aiorobo import Context, Node
from interfaces.sensor_msgs.msg import Image
from interfaces.std_msgs.msg import Header, String
from tests.dds.dds_helpers import dds_options, session_domain
from tests.dds.peer_process import build_fast_peer, fast_profile, run_peer, talk_to_listener

pytestmark = pytest.mark.anyio
WAIT = 15.0


@pytest.fixture(scope="session")
def fast_peer() -> list[str]:
    binary = build_fast_peer()
    return [str(binary), str(fast_profile(binary.parent))]


def _cmd(peer: list[str], mode: str, count: int) -> list[str]:
    return [*peer, mode, str(session_domain()), str(count)]


async def test_fast_talker_reaches_aiorobo(fast_peer: list[str]) -> None:
    async with (
        run_peer(_cmd(fast_peer, "talker", 0)) as peer,
        Context("dds", **dds_options()) as ctx,
        Node("listener", context=ctx) as node,
    ):
        sub = node.create_subscription(String, "chatter", qos=10)
        with anyio.fail_after(WAIT):
            got = [(await sub.receive()).data for _ in range(5)]
        first = int(got[0].rsplit(" ", 1)[1])
        assert got == [f"fast says {n}" for n in range(first, first + 5)]
        assert await peer.expect("matched")
        (pub,) = node.graph.publishers("/chatter")
        assert pub.type_name == "std_msgs/msg/String"


async def test_aiorobo_talker_reaches_the_fast_listener(fast_peer: list[str]) -> None:
    async with (
        run_peer(_cmd(fast_peer, "listener", 3)) as peer,
        Context("dds", **dds_options()) as ctx,
        Node("talker", context=ctx) as node,
    ):
        assert await talk_to_listener(peer, node) == [f"aiorobo says {n}" for n in range(3)]


async def test_images_both_ways_with_fast_dds(fast_peer: list[str]) -> None:
    pixels = (np.arange(640 * 480 * 3) % 251).astype(np.uint8)
    async with Context("dds", **dds_options()) as ctx, Node("camera", context=ctx) as node:
        async with run_peer(_cmd(fast_peer, "image_talker", 2)):
            sub = node.create_subscription(Image, "image", qos=5)
            with anyio.fail_after(WAIT):
                image = await sub.receive()
            assert (image.width, image.height, image.encoding) == (640, 480, "rgb8")
            assert image.header.frame_id == "fast_camera"
            assert np.array_equal(image.data, pixels)
            sub.close()
        async with run_peer(_cmd(fast_peer, "image_listener", 1)) as peer:
            await peer.expect("ready")
            pub = node.create_publisher(Image, "image", qos=5)
            assert await pub.wait_for_subscribers(1, timeout=WAIT)
            flipped = pixels[::-1].copy()
            await pub.publish(
                Image(
                    height=480,
                    width=640,
                    encoding="rgb8",
                    step=1920,
                    data=flipped,
                    header=Header(frame_id="from_aiorobo"),
                )
            )
            weights = (np.arange(flipped.size) % 7 + 1).astype(np.uint64)
            checksum = int((flipped.astype(np.uint64) * weights).sum())
            assert await peer.line(WAIT) == f"640x480 rgb8 from_aiorobo {flipped.size} {checksum}"
