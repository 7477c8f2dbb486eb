"""Run-time padding at every residue: strings of each length before 4- and 8-aligned fields.

The generated encoder folds a run-time pad into the struct run around it (a table of structs
indexed by the pad); every pad value must give rosbags' bytes, before a loop and after it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from aiorobo.codec import deserialize, serialize
from tests.codec.codec_helpers import message_class, to_rosbags

STORE = get_typestore(Stores.ROS2_JAZZY)
C = message_class


def _check(msg: Any) -> None:
    name = type(msg).__ros_spec__.name
    ours = serialize(msg)
    assert type(ours) is bytes
    assert ours.hex(" ") == bytes(STORE.serialize_cdr(to_rosbags(msg, STORE), name)).hex(" ")
    assert deserialize(ours, type(msg)) == msg


def _header(frame: str) -> Any:
    return C("std_msgs/msg/Header")(
        stamp=C("builtin_interfaces/msg/Time")(sec=7, nanosec=9), frame_id=frame
    )


@pytest.mark.parametrize("frame", ["", "a", "ab", "abc", "abcd", "abcde", "abcdef", "abcdefg"])
@pytest.mark.parametrize("encoding", ["", "m", "rgb", "rgb8", "bgra8"])
def test_image_every_pad(frame: str, encoding: str) -> None:
    _check(
        C("sensor_msgs/msg/Image")(
            header=_header(frame),
            height=1,
            width=5,
            encoding=encoding,
            is_bigendian=1,
            step=15,
            data=np.arange(15, dtype=np.uint8),
        )
    )


@pytest.mark.parametrize("frame", ["", "a", "ab", "abc", "abcd", "abcde", "abcdef", "abcdefg"])
def test_pose_stamped_pad_to_eight(frame: str) -> None:
    _check(
        C("geometry_msgs/msg/PoseStamped")(
            header=_header(frame),
            pose=C("geometry_msgs/msg/Pose")(
                position=C("geometry_msgs/msg/Point")(x=1.0, y=2.0, z=3.0),
                orientation=C("geometry_msgs/msg/Quaternion")(w=1.0),
            ),
        )
    )


@pytest.mark.parametrize("names", [[], ["x"], ["x", "yy"], ["abc", "", "abcd", "ab"]])
def test_point_cloud_loop_then_array(names: list[str]) -> None:
    field = C("sensor_msgs/msg/PointField")
    _check(
        C("sensor_msgs/msg/PointCloud2")(
            header=_header("lidar"),
            height=1,
            width=3,
            fields=[field(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate(names)],
            point_step=4,
            row_step=12,
            data=np.arange(12, dtype=np.uint8),
            is_dense=True,
        )
    )
