"""Playing bags (written by rosbags, and by aiorobo) into live subscribers."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import anyio
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.stores.ros2_jazzy import builtin_interfaces__msg__Time as Time

import aiorobo
from aiorobo import Node, QoS
from aiorobo.bag import BagError, PlaybackStatus, Player, play
from aiorobo.testing import wait_until
from interfaces.rosgraph_msgs.msg import Clock
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio

NS = 1_000_000_000
T0 = 1_700_000_000 * NS
CUSTOM = "uint32 id\nstring label\nfloat64[] values\n"


def write_rosbags_bag(path: Path) -> None:
    """A bag written by rosbags (mcap storage): 5 strings 50 ms apart, and 3 messages of a
    type aiorobo does not ship (its definition only in the bag)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    from rosbags.typesys import get_types_from_msg

    store.register(get_types_from_msg(CUSTOM, "my_robot_msgs/msg/Reading"))
    reading = store.types["my_robot_msgs/msg/Reading"]
    string = store.types["std_msgs/msg/String"]
    import numpy as np

    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        chatter = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        readings = writer.add_connection("/readings", "my_robot_msgs/msg/Reading", typestore=store)
        for i in range(5):
            raw = store.serialize_cdr(string(data=f"msg {i}"), "std_msgs/msg/String")
            writer.write(chatter, T0 + i * 50_000_000, raw)
        for i in range(3):
            msg = reading(id=i, label=f"r{i}", values=np.array([i, 0.5], dtype=np.float64))
            raw = store.serialize_cdr(msg, "my_robot_msgs/msg/Reading")
            writer.write(readings, T0 + 10_000_000 + i * 50_000_000, raw)
    _ = Time


async def collect(node: Node, topic: str, into: list[Any]) -> None:
    async with node.create_generic_subscription(topic, qos=100) as sub:
        async for raw, _ in sub.with_info():  # (plain iteration yields bare bytes today)
            into.append(raw)


async def test_plays_a_rosbags_bag_with_a_type_aiorobo_does_not_ship(tmp_path: Path) -> None:
    write_rosbags_bag(tmp_path / "bag")
    got: dict[str, list[Any]] = {"/chatter": [], "/readings": []}
    async with (
        aiorobo.Context() as ctx,
        Node("listener", context=ctx, parameter_services=False) as listener,
        Node("player", context=ctx, parameter_services=False) as player,
        anyio.create_task_group() as tg,
    ):
        for topic, into in got.items():
            tg.start_soon(collect, listener, topic, into)
        await anyio.wait_all_tasks_blocked()  # the collectors are subscribed
        started = time.monotonic()
        summary = await play(player, tmp_path / "bag")
        elapsed = time.monotonic() - started
        await wait_until(lambda: len(got["/chatter"]) == 5 and len(got["/readings"]) == 3)
        tg.cancel_scope.cancel()
    assert summary.published == {"/chatter": 5, "/readings": 3}
    assert elapsed >= 0.18  # the recorded span is 200 ms: playback is never faster
    strings = [aiorobo.deserialize(r.data, String).data for r in got["/chatter"]]
    assert strings == [f"msg {i}" for i in range(5)]
    cls = aiorobo.get_interface("my_robot_msgs/msg/Reading")
    readings = [aiorobo.deserialize(r.data, cls) for r in got["/readings"]]
    assert [(m.id, m.label, list(m.values)) for m in readings] == [
        (i, f"r{i}", [float(i), 0.5]) for i in range(3)
    ]


async def test_rate_offset_remap_topics_and_clock(tmp_path: Path) -> None:
    write_rosbags_bag(tmp_path / "bag")
    renamed: list[Any] = []
    clocks: list[Any] = []
    statuses: list[PlaybackStatus] = []
    async with (
        aiorobo.Context() as ctx,
        Node("listener", context=ctx, parameter_services=False) as listener,
        Node("player", context=ctx, parameter_services=False) as player,
        anyio.create_task_group() as tg,
    ):
        tg.start_soon(collect, listener, "/talk", renamed)
        clock_sub = listener.create_subscription(Clock, "/clock", qos=QoS.clock())

        async def follow_clock() -> None:
            async for msg in clock_sub:
                clocks.append(msg.clock.sec * NS + msg.clock.nanosec)

        tg.start_soon(follow_clock)
        await anyio.wait_all_tasks_blocked()  # the collectors are subscribed
        started = time.monotonic()
        summary = await play(
            player,
            tmp_path / "bag" / "bag.mcap",  # the bare file
            rate=2.0,
            start_offset=0.075,
            topics=["/chatter"],
            remap={"/chatter": "/talk"},
            clock_hz=200,
            progress=statuses.append,
        )
        elapsed = time.monotonic() - started
        await wait_until(lambda: len(renamed) == 3)
        tg.cancel_scope.cancel()
    assert summary.published == {"/talk": 3}  # 100, 150, 200 ms
    assert [aiorobo.deserialize(r.data, String).data for r in renamed] == [
        "msg 2",
        "msg 3",
        "msg 4",
    ]
    assert elapsed >= 0.05  # 125 ms of bag time at rate 2: never faster
    assert clocks and clocks[0] >= T0 + 75_000_000 and clocks[-1] <= T0 + 200_000_000
    assert clocks == sorted(clocks)
    assert statuses[-1].published == 3 and "Bag Time" in statuses[-1].line()


async def test_pause_resume_and_loop(tmp_path: Path) -> None:
    write_rosbags_bag(tmp_path / "bag")
    async with Node("player", parameter_services=False) as node:
        player = Player(node, tmp_path / "bag", topics=["/chatter"], paused=True, loop=True)
        async with anyio.create_task_group() as tg:
            tg.start_soon(player.run)
            await anyio.wait_all_tasks_blocked()  # the paused player waits
            assert player.status().published == 0 and player.paused
            player.resume()
            player.set_rate(10.0)
            await wait_until(lambda: player.summary.loops >= 2)
            tg.cancel_scope.cancel()
    assert player.summary.published["/chatter"] >= 10


async def test_recorded_qos_is_used_for_playback(tmp_path: Path) -> None:
    from aiorobo.bag import record

    async with (
        aiorobo.Context() as ctx,
        Node("talk", context=ctx, parameter_services=False) as talk,
        Node("rec", context=ctx, parameter_services=False) as rec,
    ):
        pub = talk.create_publisher(String, "latched", qos=QoS.latched(depth=3))
        async with record(rec, output=tmp_path / "bag"):
            assert await pub.wait_for_subscribers(1, timeout=2)
            await pub.publish(String(data="kept"))
            await anyio.wait_all_tasks_blocked()  # the recorder has written it
    async with Node("player", parameter_services=False) as node:
        player = Player(node, tmp_path / "bag")
        await player.run()
        (publisher,) = player._publishers.values()
        assert publisher.qos.durability.name == "TRANSIENT_LOCAL" and publisher.qos.depth == 3
        # a late subscriber still gets the message, as with the original latched publisher
        async with node.create_subscription(String, "latched", qos=QoS.latched(3)) as late:
            with anyio.fail_after(30):
                assert (await late.receive()).data == "kept"


async def test_bad_options_are_clear_errors(tmp_path: Path) -> None:
    write_rosbags_bag(tmp_path / "bag")
    async with Node("player", parameter_services=False) as node:
        with pytest.raises(BagError, match="rate"):
            Player(node, tmp_path / "bag", rate=0)
        with pytest.raises(BagError, match="no bag"):
            Player(node, tmp_path / "missing")
