"""Listener and broadcasters over topics (memory transport, asyncio and trio): tf2_ros's
topics, types and QoS; a late joiner gets every static broadcaster's frames; the broadcaster
of each frame is recorded; bad transforms in a TFMessage lose nothing else."""

from __future__ import annotations

import logging
import math

import anyio
import pytest

import aiorobo
from aiorobo import Durability, Node, Reliability
from aiorobo.tf import (
    Buffer,
    StaticTransformBroadcaster,
    TransformBroadcaster,
    TransformListener,
    buffer_for,
)
from interfaces.builtin_interfaces.msg import Time
from interfaces.geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from interfaces.std_msgs.msg import Header
from interfaces.tf2_msgs.msg import TFMessage

pytestmark = pytest.mark.anyio


def stamped(parent: str, child: str, sec: int = 1, x: float = 1.0) -> TransformStamped:
    return TransformStamped(
        header=Header(stamp=Time(sec=sec), frame_id=parent),
        child_frame_id=child,
        transform=Transform(translation=Vector3(x=x), rotation=Quaternion()),
    )


def plain_node(name: str, ctx: aiorobo.Context) -> Node:
    return Node(name, context=ctx, parameter_services=False)


async def test_broadcast_and_listen_with_tf2_ros_qos_and_the_broadcaster_recorded() -> None:
    async with (
        aiorobo.Context() as ctx,
        plain_node("robot", ctx) as robot,
        plain_node("consumer", ctx) as consumer,
    ):
        buffer = Buffer()
        TransformListener(consumer, buffer)
        broadcaster = TransformBroadcaster(robot)
        static = StaticTransformBroadcaster(robot)
        await static.send_transform(stamped("base_link", "laser", x=0.2))
        async with anyio.create_task_group() as tg:
            got = []

            async def wait() -> None:
                got.append(await buffer.lookup_transform("odom", "laser", Time(sec=1), 5.0))

            tg.start_soon(wait)
            await broadcaster.publisher.wait_for_subscribers(1, timeout=5)
            await broadcaster.send_transform(stamped("odom", "base_link", x=1.0))
        assert got[0].transform.translation.x == pytest.approx(1.2)
        rows = {row["frame"]: row for row in buffer.frames_table()}
        assert rows["base_link"]["broadcaster"] == "/robot"
        assert rows["laser"]["broadcaster"] == "/robot" and rows["laser"]["static"]
        graph = consumer.graph
        (tf_pub,) = graph.publishers("/tf")
        (static_pub,) = graph.publishers("/tf_static")
        assert tf_pub.type_name == "tf2_msgs/msg/TFMessage" and tf_pub.qos.depth == 100
        assert static_pub.qos.depth == 1
        assert static_pub.qos.durability is Durability.TRANSIENT_LOCAL
        assert static_pub.qos.reliability is Reliability.RELIABLE
        subs = {e.name: e.qos for e in graph.subscriptions("/tf_static")}
        assert subs["/tf_static"].depth == 100
        assert subs["/tf_static"].durability is Durability.TRANSIENT_LOCAL


async def test_a_late_listener_gets_every_static_broadcasters_frames() -> None:
    async with (
        aiorobo.Context() as ctx,
        plain_node("s1", ctx) as s1,
        plain_node("s2", ctx) as s2,
        plain_node("s3", ctx) as s3,
    ):
        for i, node in enumerate((s1, s2, s3)):
            broadcaster = StaticTransformBroadcaster(node)
            await broadcaster.send_transform(stamped("base", f"a{i}", x=float(i)))
            await broadcaster.send_transform(stamped("base", f"b{i}", x=10.0 + i))
        async with plain_node("late", ctx) as late:
            buffer = Buffer()
            TransformListener(late, buffer)
            for i in range(3):
                for child, x in ((f"a{i}", float(i)), (f"b{i}", 10.0 + i)):
                    t = await buffer.lookup_transform("base", child, timeout=5.0)
                    assert t.transform.translation.x == x
            raw = late.create_subscription(TFMessage, "/tf_static", qos=buffer_qos())
            messages = [await raw.receive() for _ in range(3)]
            # one latched message per broadcaster, holding all of its frames
            assert sorted(len(m.transforms) for m in messages) == [2, 2, 2]


def buffer_qos() -> aiorobo.QoS:
    from aiorobo.tf._ros import STATIC_LISTENER_QOS

    return STATIC_LISTENER_QOS


async def test_buffer_for_in_decorator_style() -> None:
    async with aiorobo.Context() as ctx:
        node = plain_node("follower", ctx)
        buffer = buffer_for(node)
        assert buffer_for(node) is buffer
        result: list[float] = []
        done = anyio.Event()

        @node.task()
        async def follow() -> None:
            t = await buffer.lookup_transform("map", "robot", timeout=5.0)
            result.append(t.transform.translation.x)
            done.set()

        async with node, plain_node("mapper", ctx) as mapper:
            await StaticTransformBroadcaster(mapper).send_transform(stamped("map", "robot", x=3))
            with anyio.fail_after(10):
                await done.wait()
    assert result == [3.0]


async def test_bad_transforms_in_a_message_are_dropped_and_logged_and_the_rest_kept(
    caplog: pytest.LogCaptureFixture,
) -> None:
    async with (
        aiorobo.Context() as ctx,
        plain_node("bad", ctx) as bad,
        plain_node("listener", ctx) as listener,
    ):
        buffer = Buffer()
        TransformListener(listener, buffer)
        nan = stamped("odom", "wheel", x=math.nan)
        self_loop = stamped("odom", "odom")
        good = stamped("odom", "base", x=4.0)
        broadcaster = TransformBroadcaster(bad)
        await broadcaster.publisher.wait_for_subscribers(1, timeout=5)
        with caplog.at_level(logging.ERROR):
            await broadcaster.send_transform([nan, self_loop, good])
            t = await buffer.lookup_transform("odom", "base", timeout=5.0)
        assert t.transform.translation.x == 4.0
        assert "TF_NAN_INPUT" in caplog.text and "TF_SELF_TRANSFORM" in caplog.text
        assert 'authority "/bad"' in caplog.text
        assert buffer.rejected == {"TF_NAN_INPUT": 1, "TF_SELF_TRANSFORM": 1}
