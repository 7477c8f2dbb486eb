"""aiorobo against a C peer on Debian's Cyclone DDS 0.10 (the series ROS 2 Jazzy uses),
built by the tests: topics both ways, an Image, a QoS mismatch, services both ways in
rmw_cyclonedds's request-header layout, the graph from its ros_discovery_info, and a peer
killed with -9."""

from __future__ import annotations

from pathlib import Path

import anyio
import numpy as np
import pytest

from aiorobo import Context, Node, QoS, ServiceUnavailable
from aiorobo.transport._base import IncompatibleQoS
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.sensor_msgs.msg import Image
from interfaces.std_msgs.msg import Header, String
from tests.dds.dds_helpers import dds_options, session_domain
from tests.dds.peer_process import build_cyclone_peer, run_peer, talk_to_listener

pytestmark = pytest.mark.anyio
WAIT = 10.0


@pytest.fixture(scope="session")
def peer_binary() -> Path:
    return build_cyclone_peer()


def _peer(binary: Path, mode: str, count: int = 5) -> list[str]:
    return [str(binary), mode, str(session_domain()), str(count)]


def _pixels() -> np.ndarray:
    return (np.arange(640 * 480 * 3) % 251).astype(np.uint8)


def _checksum(data: np.ndarray) -> int:
    weights = np.arange(len(data)) % 7 + 1
    return int((data.astype(np.uint64) * weights.astype(np.uint64)).sum())


async def test_peer_talker_reaches_aiorobo_and_its_node_is_in_the_graph(peer_binary: Path) -> None:
    async with (
        run_peer(_peer(peer_binary, "talker")) as peer,
        Context("dds", **dds_options()) as ctx,
        Node("listener", context=ctx) as node,
    ):
        sub = node.create_subscription(String, "chatter", qos=10)
        with anyio.fail_after(WAIT):
            got = [(await sub.receive()).data for _ in range(5)]
        first = int(got[0].rsplit(" ", 1)[1])
        assert got == [f"c says {n}" for n in range(first, first + 5)]
        assert await node.graph.wait_for_node("/c_peer", timeout=WAIT)
        (pub,) = node.graph.publishers("/chatter")
        assert pub.node_fqn == "/c_peer"
        assert pub.type_name == "std_msgs/msg/String"
        assert pub.type_hash == String.__ros_hash__
        assert await peer.expect("matched")


async def test_aiorobo_talker_reaches_the_peer_listener(peer_binary: Path) -> None:
    async with (
        run_peer(_peer(peer_binary, "listener", 3)) as peer,
        Context("dds", **dds_options()) as ctx,
        Node("talker", context=ctx) as node,
    ):
        await peer.expect("ready", timeout=WAIT)
        # the peer deletes its participant right after the last message it prints: its node
        # is looked for in the graph while it certainly runs, before anything is sent to it
        assert await node.graph.wait_for_node("/c_listener", timeout=WAIT)
        lines = await talk_to_listener(peer, node, ready_seen=True)
        assert lines == [f"aiorobo says {n}" for n in range(3)]


async def test_images_both_ways(peer_binary: Path) -> None:
    async with Context("dds", **dds_options()) as ctx, Node("camera", context=ctx) as node:
        async with run_peer(_peer(peer_binary, "image_talker", 2)):
            sub = node.create_subscription(Image, "image", qos=5)
            with anyio.fail_after(WAIT):
                image = await sub.receive()
            assert (image.width, image.height, image.encoding, image.step) == (
                640,
                480,
                "rgb8",
                1920,
            )
            assert image.header.frame_id == "camera"
            assert np.array_equal(image.data, _pixels())
            sub.close()
        async with run_peer(_peer(peer_binary, "image_listener", 1)) as peer:
            await peer.expect("ready")
            pub = node.create_publisher(Image, "image", qos=5)
            assert await pub.wait_for_subscribers(1, timeout=WAIT)
            pixels = _pixels()[::-1].copy()
            await pub.publish(
                Image(
                    height=480,
                    width=640,
                    encoding="rgb8",
                    step=1920,
                    data=pixels,
                    header=Header(frame_id="from_aiorobo"),
                )
            )
            line = await peer.line()
            assert line == f"640x480 rgb8 from_aiorobo {pixels.size} {_checksum(pixels)}"


async def test_best_effort_writer_and_reliable_reader_do_not_connect(peer_binary: Path) -> None:
    async with (
        run_peer(_peer(peer_binary, "lossy_talker")) as peer,
        Context("dds", **dds_options()) as ctx,
        Node("strict", context=ctx) as node,
    ):
        sub = node.create_subscription(String, "lossy", qos=QoS(depth=5))
        with anyio.fail_after(WAIT):
            async for event in sub.events():
                if isinstance(event, IncompatibleQoS):
                    break
        assert isinstance(event, IncompatibleQoS) and event.policy.name == "RELIABILITY"
        line = await peer.expect("incompatible")
        assert line.split()[3] == "11" and line.endswith("matched 0")  # RELIABILITY_QOS_POLICY_ID
        assert sub.statistics().received == 0 and sub.publisher_count == 0


async def test_aiorobo_client_calls_the_peer_server(peer_binary: Path) -> None:
    async with (
        run_peer(_peer(peer_binary, "server")) as peer,
        Context("dds", **dds_options()) as ctx,
        Node("caller", context=ctx) as node,
    ):
        client = node.create_client(AddTwoInts, "add_two_ints")
        assert await client.wait_for_service(timeout=WAIT)
        for a in (2, 40):
            response = await client.call(AddTwoInts.Request(a=a, b=3), timeout=WAIT)
            assert response.sum == a + 3
        assert (await peer.expect("served")).startswith("served 2+3 seq")
        assert await node.graph.wait_for_node("/c_server", timeout=WAIT)
        assert node.graph.services("/add_two_ints")[0].node_fqn == "/c_server"


async def test_peer_client_calls_an_aiorobo_server(peer_binary: Path) -> None:
    async def add(request: AddTwoInts.Request) -> AddTwoInts.Response:
        return AddTwoInts.Response(sum=request.a + request.b)

    async with Context("dds", **dds_options()) as ctx, Node("adder", context=ctx) as node:
        node.create_service(AddTwoInts, "add_two_ints", add)
        async with run_peer(_peer(peer_binary, "client", 40)) as peer:
            assert await peer.expect("sum", timeout=WAIT) == "sum 42"


async def test_a_killed_peer_leaves_the_graph_and_fails_pending_calls(peer_binary: Path) -> None:
    lease = 1.0
    async with (
        run_peer(_peer(peer_binary, "silent_server"), lease=lease) as peer,
        Context("dds", **dds_options()) as ctx,
        Node("caller", context=ctx) as node,
    ):
        client = node.create_client(AddTwoInts, "add_two_ints")
        assert await client.wait_for_service(timeout=WAIT)
        assert await node.graph.wait_for_node("/c_server", timeout=WAIT)
        outcome: list[BaseException] = []

        async def call() -> None:
            try:
                await client.call(AddTwoInts.Request(a=1, b=1), timeout=WAIT * 2)
            except ServiceUnavailable as exc:
                outcome.append(exc)

        async with anyio.create_task_group() as tg:
            tg.start_soon(call)
            await peer.expect("took seq")
            peer.kill()
        assert outcome, "the pending call did not fail with ServiceUnavailable"
        with anyio.fail_after(WAIT):
            while "/c_server" in node.graph.node_names():
                await anyio.sleep(0.05)
        assert not node.graph.services("/add_two_ints")


async def test_a_bag_records_the_peer_topic(peer_binary: Path, tmp_path: Path) -> None:
    from aiorobo.bag import read, record

    async with (
        run_peer(_peer(peer_binary, "talker")),
        Context("dds", **dds_options()) as ctx,
        Node("recorder", context=ctx) as node,
        record(node, ["/chatter"], tmp_path / "bag") as recorder,
    ):
        with anyio.fail_after(WAIT):
            while recorder.message_counts().get("/chatter", 0) < 3:
                await anyio.sleep(0.05)
    texts = [msg.data for _topic, msg, _stamp in read(tmp_path / "bag")]
    first = int(texts[0].rsplit(" ", 1)[1])
    assert texts[:3] == [f"c says {n}" for n in range(first, first + 3)]


def test_the_cli_lists_and_echoes_the_peer_topic_over_dds(peer_binary: Path) -> None:
    import os
    import subprocess
    import sys

    from tests.dds.dds_helpers import loopback_config

    env = dict(
        os.environ,
        CYCLONEDDS_URI=loopback_config(),
        ROS_AUTOMATIC_DISCOVERY_RANGE="SYSTEM_DEFAULT",
        ROS_DOMAIN_ID=str(session_domain()),
    )
    peer = subprocess.Popen(_peer(peer_binary, "talker"), env=env, stdout=subprocess.DEVNULL)
    try:
        cli = [sys.executable, "-m", "aiorobo.cli", "--transport", "dds"]
        echo = subprocess.run([*cli, "topic", "echo", "/chatter", "--once", "--timeout", "20"],
                              env=env, capture_output=True, text=True, timeout=60)  # fmt: skip
        assert echo.stdout.startswith("data: c says "), echo.stdout + echo.stderr
        listed = subprocess.run([*cli, "topic", "list", "-t"], env=env, capture_output=True,
                                text=True, timeout=60)  # fmt: skip
        assert "/chatter [std_msgs/msg/String]" in listed.stdout, listed.stdout + listed.stderr
    finally:
        peer.kill()
        peer.wait()
