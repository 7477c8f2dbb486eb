"""A ROS 2 bag with /tf and /tf_static (written by rosbags, an independent CDR encoder) played
by aiorobo's bag player into a TransformListener's Buffer."""

from __future__ import annotations

from pathlib import Path

import anyio
import pytest

import aiorobo
from aiorobo import Node
from aiorobo.bag import play
from aiorobo.tf import Buffer, TransformListener

rosbags = pytest.importorskip("rosbags")

pytestmark = pytest.mark.anyio
NS = 1_000_000_000
T0 = 1_700_000_000 * NS
STEP = 20_000_000  # 50 Hz


def write_tf_bag(path: Path) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    t = store.types
    Time = t["builtin_interfaces/msg/Time"]
    Header = t["std_msgs/msg/Header"]
    Vector3 = t["geometry_msgs/msg/Vector3"]
    Quaternion = t["geometry_msgs/msg/Quaternion"]
    Transform = t["geometry_msgs/msg/Transform"]
    TransformStamped = t["geometry_msgs/msg/TransformStamped"]
    TFMessage = t["tf2_msgs/msg/TFMessage"]

    def stamped(stamp: int, parent: str, child: str, x: float) -> object:
        sec, nanosec = divmod(stamp, NS)
        return TransformStamped(
            header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=parent),
            child_frame_id=child,
            transform=Transform(
                translation=Vector3(x=x, y=0.0, z=0.0),
                rotation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
            ),
        )

    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def qos(depth: int, durability: QosDurability) -> Qos:
        """The QoS a recorder stores for tf2_ros's publishers."""
        never = QosTime(sec=0, nsec=0)
        return Qos(
            QosHistory.KEEP_LAST,
            depth,
            QosReliability.RELIABLE,
            durability,
            never,
            never,
            QosLiveliness.AUTOMATIC,
            never,
            False,
        )

    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        tf = writer.add_connection(
            "/tf",
            "tf2_msgs/msg/TFMessage",
            typestore=store,
            offered_qos_profiles=[qos(100, QosDurability.VOLATILE)],
        )
        static = writer.add_connection(
            "/tf_static",
            "tf2_msgs/msg/TFMessage",
            typestore=store,
            offered_qos_profiles=[qos(1, QosDurability.TRANSIENT_LOCAL)],
        )
        message = TFMessage(transforms=[stamped(T0, "base_link", "laser", 0.25)])  # type: ignore[arg-type]
        writer.write(static, T0, store.serialize_cdr(message, "tf2_msgs/msg/TFMessage"))
        for i in range(10):
            stamp = T0 + i * STEP
            message = TFMessage(
                transforms=[  # type: ignore[arg-type]
                    stamped(stamp, "odom", "base_link", 0.1 * i),
                    stamped(stamp, "map", "odom", 5.0),
                ]
            )
            writer.write(tf, stamp, store.serialize_cdr(message, "tf2_msgs/msg/TFMessage"))


async def test_a_rosbags_bag_with_tf_plays_into_a_buffer(tmp_path: Path) -> None:
    write_tf_bag(tmp_path / "bag")
    async with (
        aiorobo.Context() as ctx,
        Node("listener", context=ctx, parameter_services=False) as listener,
        Node("player", context=ctx, parameter_services=False) as player,
    ):
        buffer = Buffer()
        TransformListener(listener, buffer)
        await anyio.lowlevel.checkpoint()
        summary = await play(player, tmp_path / "bag")
        assert summary.published == {"/tf": 10, "/tf_static": 1}
        last = await buffer.lookup_transform("map", "laser", (T0 + 9 * STEP) / NS, timeout=5.0)
    assert last.transform.translation.x == pytest.approx(5.0 + 0.9 + 0.25)
    middle, stamp = buffer.lookup_pose("map", "laser", T0 + 4 * STEP + STEP // 2)
    assert middle[0] == pytest.approx(5.0 + 0.45 + 0.25)  # interpolated between two messages
    assert stamp == T0 + 4 * STEP + STEP // 2
    rows = {row["frame"]: row for row in buffer.frames_table()}
    assert rows["base_link"]["samples"] == 10 and rows["laser"]["static"]
    assert rows["base_link"]["broadcaster"] == "/player"
