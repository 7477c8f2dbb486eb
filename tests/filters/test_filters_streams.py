"""Synchronizers and the Cache on live subscriptions (memory transport, asyncio and trio)."""

from __future__ import annotations

import anyio
import pytest

from aiorobo import Context, Node
from aiorobo.filters import Cache, approximate_time, exact_time
from interfaces.builtin_interfaces.msg import Time
from interfaces.sensor_msgs.msg import CameraInfo, Image
from interfaces.std_msgs.msg import Header

pytestmark = pytest.mark.anyio
NS = 1_000_000_000


def header(ns: int) -> Header:
    return Header(stamp=Time(sec=ns // NS, nanosec=ns % NS), frame_id="camera")


async def test_approximate_time_pairs_image_and_camera_info() -> None:
    async with Context() as ctx, Node("sync", context=ctx) as node:
        image_pub = node.create_publisher(Image, "/camera/image")
        info_pub = node.create_publisher(CameraInfo, "/camera/camera_info")
        image_sub = node.create_subscription(Image, "/camera/image")
        info_sub = node.create_subscription(CameraInfo, "/camera/camera_info")
        pairs = []
        with anyio.fail_after(5):
            async with anyio.create_task_group() as tg:

                async def publish() -> None:
                    for k in range(6):
                        t = k * 100_000_000  # 10 Hz, camera_info 3 ms late
                        await image_pub.publish(Image(header=header(t), width=k))
                        await anyio.sleep(0)
                        await info_pub.publish(CameraInfo(header=header(t + 3_000_000)))
                        await anyio.sleep(0)

                tg.start_soon(publish)
                async for image, info in approximate_time(image_sub, info_sub, slop=0.01):
                    pairs.append((image.width, info.header.stamp.nanosec))
                    if len(pairs) == 5:  # the 6th waits for a 7th image, as in ROS
                        break
    assert pairs == [(k, k * 100_000_000 + 3_000_000) for k in range(5)]


async def test_exact_time_and_the_end_of_a_subscription() -> None:
    async with Node("sync") as node:
        pub_a = node.create_publisher(Image, "a")
        pub_b = node.create_publisher(Image, "b")
        sub_a = node.create_subscription(Image, "a")
        sub_b = node.create_subscription(Image, "b")
        sync = exact_time(sub_a, sub_b, queue_size=5)
        await pub_a.publish(Image(header=header(1), width=1))
        await pub_a.publish(Image(header=header(2), width=2))
        await pub_b.publish(Image(header=header(2), width=20))
        with anyio.fail_after(2):
            a, b = await anext(sync)
        assert (a.width, b.width) == (2, 20)
        assert sync.dropped == 1
        sub_b.close()
        with anyio.fail_after(2):
            assert [t async for t in sync] == []


async def test_waiting_synchronizer_ends_when_a_subscription_closes() -> None:
    async with Node("sync") as node:
        sub_a = node.create_subscription(Image, "a")
        sub_b = node.create_subscription(Image, "b")

        async def close_later() -> None:
            await anyio.wait_all_tasks_blocked()  # the synchronizer waits
            sub_a.close()

        with anyio.fail_after(2):
            async with anyio.create_task_group() as tg:
                tg.start_soon(close_later)
                assert [t async for t in approximate_time(sub_a, sub_b)] == []


async def test_cache_queries() -> None:
    async with Node("cache") as node:
        pub = node.create_publisher(Image, "image")
        sub = node.create_subscription(Image, "image", qos=20)
        cache = Cache(sub, cache_size=4)
        assert cache.get_latest_time() is None and cache.get_elem_before(10) is None
        for t in (30, 10, 20, 50, 40):  # out of order; 5 messages for 4 places
            await pub.publish(Image(header=header(t), width=t))
        widths = lambda msgs: [m.width for m in msgs]  # noqa: E731
        # ROS evicts the oldest stamp when full, then inserts in order: 10 went when 40 came
        assert len(cache) == 4
        assert (cache.get_oldest_time(), cache.get_latest_time()) == (20, 50)
        assert widths(cache.get_interval(20, 40)) == [20, 30, 40]
        assert widths(cache.get_interval(21, 39)) == [30]
        assert widths(cache.get_surrounding_interval(25, 35)) == [20, 30, 40]
        assert widths(cache.get_surrounding_interval(0, 100)) == [20, 30, 40, 50]
        assert cache.get_elem_before(35).width == 30  # type: ignore[union-attr]
        assert cache.get_elem_before(30).width == 30  # type: ignore[union-attr]
        assert cache.get_elem_after(31).width == 40  # type: ignore[union-attr]
        assert cache.get_elem_after(51) is None
        assert cache.get_elem_before(20e-9).width == 20  # type: ignore[union-attr]  # float seconds
        assert cache.get_elem_before(Time(sec=0, nanosec=45)).width == 40  # type: ignore[arg-type, union-attr]


async def test_cache_run_feeds_it_in_the_background() -> None:
    async with Node("cache") as node:
        pub = node.create_publisher(Image, "image")
        sub = node.create_subscription(Image, "image")
        cache = Cache(sub, cache_size=100)
        with anyio.fail_after(2):
            async with anyio.create_task_group() as tg:
                tg.start_soon(cache.run)
                for t in range(25):  # more than the subscription's depth of 10
                    await pub.publish(Image(header=header(t)))
                    await anyio.sleep(0)
                sub.close()
        assert len(cache) == 25 and cache.get_latest_time() == 24
