"""Session options of #14: shared memory, meshed routers' configuration, the KEEP_ALL sender."""

from __future__ import annotations

import json

import anyio
import numpy as np
import pytest

from aiorobo import Context, History, Node, QoS, TransportError
from aiorobo.transport.zenoh._config import router_config, shm_options
from interfaces.sensor_msgs.msg import Image
from tests.zenoh.zenoh_helpers import zenoh_options

pytestmark = pytest.mark.anyio


def test_shared_memory_options_follow_rmw_zenoh_variables() -> None:
    options = shm_options({"ZENOH_SHM_ALLOC_SIZE": "1048576"})
    assert options["transport/shared_memory/enabled"] is True
    assert options["transport/shared_memory/transport_optimization/pool_size"] == 1048576
    threshold = "transport/shared_memory/transport_optimization/message_size_threshold"
    assert options[threshold] == 3072
    assert shm_options({"ZENOH_SHM_MESSAGE_SIZE_THRESHOLD": "4096"})[threshold] == 4096
    with pytest.raises(TransportError, match="ZENOH_SHM_ALLOC_SIZE"):
        shm_options({"ZENOH_SHM_ALLOC_SIZE": "lots"})


def test_router_connect_meshes_with_other_routers() -> None:
    config = router_config(connect=["tcp/127.0.0.1:7448"], env={})
    assert json.loads(config.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7448"]
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False


async def test_images_arrive_whole_with_shared_memory_on_both_ends(router: str) -> None:
    options = {**zenoh_options(router), "shared_memory": True}
    qos = QoS(depth=10, history=History.KEEP_ALL)
    pixels = np.arange(640 * 480, dtype=np.uint32).view(np.uint8)
    async with (
        Context("zenoh", **options) as a,
        Context("zenoh", **options) as b,
        Node("camera", context=a) as camera,
        Node("viewer", context=b) as viewer,
    ):
        pub = camera.create_publisher(Image, "image", qos=qos)
        sub = viewer.create_subscription(Image, "image", qos=qos)
        assert await pub.wait_for_subscribers(1, timeout=10)
        for n in range(20):
            await pub.publish(Image(height=480, width=640, encoding="rgba8", step=n, data=pixels))
        with anyio.fail_after(10):
            got = [await sub.receive() for _ in range(20)]
        assert [m.step for m in got] == list(range(20))
        assert all(np.array_equal(m.data, pixels) for m in got)
