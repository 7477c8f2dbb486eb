"""Decoded numeric arrays are read-only views of the input; decoding cost ignores payload size."""

from __future__ import annotations

import timeit
from typing import Any

import numpy as np
import pytest

from aiorobo.codec import deserialize, serialize
from tests.codec.codec_helpers import adhoc_class, message_class


def _image(height: int, width: int) -> Any:
    data = np.arange(height * width * 3, dtype=np.uint32).astype(np.uint8)
    return message_class("sensor_msgs/msg/Image")(
        height=height, width=width, encoding="rgb8", step=width * 3, data=data
    )


def _cloud(points: int) -> Any:
    return message_class("sensor_msgs/msg/PointCloud2")(
        height=1, width=points, point_step=16, data=np.ones(points * 16, np.uint8)
    )


@pytest.mark.parametrize("make", [lambda: _image(48, 64), lambda: _cloud(1000)])
@pytest.mark.parametrize("wrap", [bytes, bytearray, memoryview])
def test_payload_is_a_read_only_view(make: Any, wrap: Any) -> None:
    msg = make()
    buffer = wrap(serialize(msg))
    decoded = deserialize(buffer, type(msg))
    assert np.shares_memory(decoded.data, np.frombuffer(buffer, np.uint8))
    assert not decoded.data.flags.writeable
    assert np.array_equal(decoded.data, msg.data)


def test_float32_arrays_are_views_too() -> None:
    scan_cls = message_class("sensor_msgs/msg/LaserScan")
    scan = scan_cls(ranges=np.linspace(0, 1, 100, dtype=np.float32))
    data = serialize(scan)
    decoded = deserialize(data, scan_cls)  # type: ignore[var-annotated]
    assert np.shares_memory(decoded.ranges, np.frombuffer(data, np.uint8))
    assert decoded.ranges.dtype == np.float32


def test_misaligned_views_are_copied() -> None:
    cls = adhoc_class("float64[] d")
    data = serialize(cls(d=[1.0, 2.0]))
    # In a bytes object the payload sits at 4 mod 8: the float64s would be misaligned.
    decoded = deserialize(data, cls)  # type: ignore[var-annotated]
    assert decoded.d.flags.aligned
    assert decoded.d.tolist() == [1.0, 2.0]


def test_serialized_payload_is_one_copy() -> None:
    msg = _image(480, 640)
    data = serialize(msg)
    assert data[-len(msg.data) :] == msg.data.tobytes()


def test_decode_time_does_not_grow_with_payload() -> None:
    small, large = _image(8, 8), _image(1080, 1920)
    cls = type(small)
    times = []
    for msg in (small, large):
        data = serialize(msg)
        times.append(min(timeit.repeat(lambda d=data: deserialize(d, cls), number=50, repeat=5)))  # type: ignore[misc]
    # A copy of the 6 MB payload would cost >20x the small decode; views cost the same.
    assert times[1] < 5 * times[0]


def _imu() -> Any:
    imu = message_class("sensor_msgs/msg/Imu")()
    imu.orientation_covariance = np.arange(9, dtype=np.float64)
    imu.angular_velocity_covariance = np.arange(9, dtype=np.float64) + 100
    imu.linear_acceleration_covariance = np.arange(9, dtype=np.float64) + 200
    imu.angular_velocity.z, imu.linear_acceleration.x = 7.5, -2.25
    return imu


@pytest.mark.parametrize("wrap", [bytes, bytearray, memoryview])
def test_fixed_arrays_of_one_run_are_read_only_and_in_place(wrap: Any) -> None:
    """Imu's three covariances sit between Vector3 fields: each decodes to its own values,
    read-only, whatever the buffer, and so do the fields around them."""
    imu = _imu()
    decoded = deserialize(wrap(serialize(imu)), type(imu))
    for name in (
        "orientation_covariance",
        "angular_velocity_covariance",
        "linear_acceleration_covariance",
    ):
        array = getattr(decoded, name)
        assert array.tolist() == getattr(imu, name).tolist(), name
        assert array.flags.aligned and not array.flags.writeable, name
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0
    assert decoded.angular_velocity.z == 7.5 and decoded.linear_acceleration.x == -2.25


@pytest.mark.parametrize("wrap", [bytes, bytearray, memoryview])
def test_fixed_arrays_of_mixed_8_byte_types_in_one_run(wrap: Any) -> None:
    cls = adhoc_class("float64[3] a\nint32 between\nint64[2] b\nuint64[2] c\nfloat64 after")
    msg = cls(a=[0.5, 1.5, 2.5], between=-7, b=[-1, 2**40], c=[3, 2**63], after=9.0)
    decoded = deserialize(wrap(serialize(msg)), cls)  # type: ignore[var-annotated]
    assert decoded.a.tolist() == [0.5, 1.5, 2.5] and decoded.a.dtype == np.float64
    assert decoded.b.tolist() == [-1, 2**40] and decoded.b.dtype == np.int64
    assert decoded.c.tolist() == [3, 2**63] and decoded.c.dtype == np.uint64
    assert (decoded.between, decoded.after) == (-7, 9.0)
    assert not any(x.flags.writeable for x in (decoded.a, decoded.b, decoded.c))
