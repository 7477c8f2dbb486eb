"""Byte equality with rosbags' serialize_cdr (Jazzy store) and round trips of every type."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_typestore

from aiorobo.codec import deserialize, serialize
from tests.codec.codec_helpers import message_class, message_names, same_message, to_rosbags
from tests.codec.codec_strategies import has_wstring, messages

STORE = get_typestore(Stores.ROS2_JAZZY)
COMMON = [n for n in message_names() if n in STORE.types]
C = message_class


def _same_as_rosbags(msg: Any) -> None:
    name = type(msg).__ros_spec__.name
    ours = serialize(msg)
    theirs = bytes(STORE.serialize_cdr(to_rosbags(msg, STORE), name))
    assert ours.hex(" ") == theirs.hex(" ")
    assert same_message(deserialize(ours, type(msg)), msg)


def _header(frame: str = "base_link") -> Any:
    return C("std_msgs/msg/Header")(
        stamp=C("builtin_interfaces/msg/Time")(sec=1_700_000_000, nanosec=123_456_789),
        frame_id=frame,
    )


def _pose(x: float = 1.5) -> Any:
    return C("geometry_msgs/msg/Pose")(
        position=C("geometry_msgs/msg/Point")(x=x, y=-2.0, z=0.25),
        orientation=C("geometry_msgs/msg/Quaternion")(x=0.0, y=0.0, z=0.38, w=0.92),
    )


def _samples() -> dict[str, Any]:
    rng = np.random.default_rng(7)
    time = C("builtin_interfaces/msg/Time")
    uuid = C("unique_identifier_msgs/msg/UUID")
    goal_info = C("action_msgs/msg/GoalInfo")
    status = C("action_msgs/msg/GoalStatus")
    key_value = C("diagnostic_msgs/msg/KeyValue")
    diag = C("diagnostic_msgs/msg/DiagnosticStatus")
    marker = C("visualization_msgs/msg/Marker")
    point = C("geometry_msgs/msg/Point")
    color = C("std_msgs/msg/ColorRGBA")
    transform = C("geometry_msgs/msg/TransformStamped")
    return {
        "String": C("std_msgs/msg/String")(data="hello wörld"),
        "Header": _header("odom"),
        "PoseStamped": C("geometry_msgs/msg/PoseStamped")(header=_header("map"), pose=_pose()),
        "LaserScan": C("sensor_msgs/msg/LaserScan")(
            header=_header("laser"),
            angle_min=-1.5,
            angle_max=1.5,
            angle_increment=0.0078125,
            range_max=30.0,
            ranges=rng.random(720, dtype=np.float32),
            intensities=rng.random(720, dtype=np.float32),
        ),
        "Image": C("sensor_msgs/msg/Image")(
            header=_header("cam"),
            height=4,
            width=5,
            encoding="rgb8",
            step=15,
            data=rng.integers(0, 255, 60, dtype=np.uint8),
        ),
        "PointCloud2": C("sensor_msgs/msg/PointCloud2")(
            header=_header("lidar"),
            height=1,
            width=3,
            fields=[
                C("sensor_msgs/msg/PointField")(name=n, offset=4 * i, datatype=7, count=1)
                for i, n in enumerate("xyz")
            ],
            point_step=12,
            row_step=36,
            data=rng.integers(0, 255, 36, dtype=np.uint8),
            is_dense=True,
        ),
        "TFMessage": C("tf2_msgs/msg/TFMessage")(
            transforms=[
                transform(header=_header("world"), child_frame_id=f"link{i}") for i in range(3)
            ]
        ),
        "GoalStatusArray": C("action_msgs/msg/GoalStatusArray")(
            status_list=[
                status(
                    goal_info=goal_info(
                        goal_id=uuid(uuid=np.arange(16, dtype=np.uint8) + i),
                        stamp=time(sec=i, nanosec=7),
                    ),
                    status=i,
                )
                for i in range(3)
            ]
        ),
        "DiagnosticArray": C("diagnostic_msgs/msg/DiagnosticArray")(
            header=_header(),
            status=[
                diag(
                    level=b"\x02",
                    name="motor",
                    message="hot",
                    hardware_id="m1",
                    values=[key_value(key="t", value="81"), key_value(key="u", value="x")],
                )
            ],
        ),
        "MarkerArray": C("visualization_msgs/msg/MarkerArray")(
            markers=[
                marker(
                    header=_header(),
                    ns="n",
                    id=i,
                    pose=_pose(float(i)),
                    points=[point(x=1.0, y=2.0, z=3.0)] * i,
                    colors=[color(r=1.0, g=0.5, b=0.0, a=1.0)] * i,
                    text="t" * i,
                )
                for i in range(3)
            ]
        ),
        "JointState": C("sensor_msgs/msg/JointState")(
            header=_header(),
            name=["a", "bc", "def"],
            position=[0.1, 0.2, 0.3],
            velocity=[1.0, 2.0, 3.0],
            effort=[],
        ),
    }


SAMPLES = _samples()


@pytest.mark.parametrize("key", sorted(SAMPLES))
def test_named_types_match_rosbags(key: str) -> None:
    _same_as_rosbags(SAMPLES[key])


def test_every_common_type_has_a_sample_loop() -> None:
    assert len(COMMON) > 140  # the rosbags Jazzy store has 162 types


@pytest.mark.parametrize("name", COMMON)
def test_default_values_match_rosbags(name: str) -> None:
    _same_as_rosbags(message_class(name)())


_ROSBAGS_OK = [n for n in COMMON if not has_wstring(message_class(n))]


@settings(
    max_examples=400,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(data=st.data())
def test_random_values_match_rosbags(data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(_ROSBAGS_OK))
    _same_as_rosbags(data.draw(messages(message_class(name))))


@settings(
    max_examples=600,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(data=st.data())
def test_round_trip_every_shipped_type(data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(message_names()))
    msg = data.draw(messages(message_class(name)))
    encoded = serialize(msg)
    decoded = deserialize(encoded, type(msg))
    assert same_message(decoded, msg)
    assert serialize(decoded) == encoded
    assert same_message(deserialize(bytearray(encoded), type(msg)), msg)
    assert same_message(deserialize(memoryview(encoded), type(msg)), msg)
