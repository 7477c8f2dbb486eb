"""Image and PointCloud2 <-> numpy (zero-copy views)."""

from __future__ import annotations

import numpy as np
import pytest

from aiorobo._errors import InterfaceError
from aiorobo.convert import (
    image_to_numpy,
    numpy_to_image,
    numpy_to_pointcloud2,
    pointcloud2_to_numpy,
)
from interfaces.sensor_msgs.msg import Image, PointCloud2, PointField
from interfaces.std_msgs.msg import Header


@pytest.mark.parametrize(
    ("encoding", "dtype", "channels"),
    [
        ("rgb8", np.uint8, 3),
        ("bgra8", np.uint8, 4),
        ("mono8", np.uint8, 1),
        ("mono16", np.uint16, 1),
        ("16UC1", np.uint16, 1),
        ("32FC1", np.float32, 1),
        ("64FC3", np.float64, 3),
    ],
)
def test_image_round_trip_zero_copy(encoding: str, dtype: type, channels: int) -> None:
    shape = (4, 5) if channels == 1 else (4, 5, channels)
    pixels = (np.arange(np.prod(shape)) % 200).astype(dtype).reshape(shape)  # type: ignore[var-annotated]
    img = numpy_to_image(pixels, encoding, header=Header(frame_id="cam"))
    assert (img.height, img.width, img.encoding) == (4, 5, encoding)
    assert img.step == 5 * channels * np.dtype(dtype).itemsize
    assert img.header.frame_id == "cam" and img.is_bigendian == 0
    assert np.shares_memory(img.data, pixels)
    back = image_to_numpy(img)
    assert back.shape == shape and back.dtype == dtype
    assert np.array_equal(back, pixels) and np.shares_memory(back, img.data)


def test_image_with_row_padding_is_a_strided_view() -> None:
    data = np.zeros(3 * 8, np.uint8)
    data.reshape(3, 8)[:, :6] = np.arange(18).reshape(3, 6)
    img = Image(height=3, width=2, encoding="rgb8", step=8, data=data)
    view = image_to_numpy(img)
    assert view.shape == (3, 2, 3) and np.shares_memory(view, img.data)
    assert view[2, 1].tolist() == [15, 16, 17]


def test_sealed_image_gives_read_only_view_and_big_endian() -> None:
    img = numpy_to_image(np.array([[1, 258]], dtype=">u2"), "mono16")
    assert img.is_bigendian == 1
    img._seal()
    view = image_to_numpy(img)
    assert view.tolist() == [[1, 258]] and not view.flags.writeable


def test_image_errors() -> None:
    with pytest.raises(InterfaceError, match="encoding"):
        numpy_to_image(np.zeros((2, 2, 3), np.uint8), "mono8")
    with pytest.raises(InterfaceError, match="needs uint8"):
        numpy_to_image(np.zeros((2, 2, 3), np.float32), "rgb8")
    with pytest.raises(InterfaceError, match="unsupported"):
        image_to_numpy(Image(encoding="weird", height=1, width=1, step=1, data=[0]))
    with pytest.raises(InterfaceError, match="bytes"):
        image_to_numpy(Image(encoding="mono8", height=2, width=2, step=2, data=[0, 0]))


def test_pointcloud_round_trip_zero_copy() -> None:
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<u2")])
    points = np.zeros(5, dtype)
    points["x"] = np.arange(5)
    points["intensity"] = 7
    cloud = numpy_to_pointcloud2(points, header=Header(frame_id="lidar"))
    assert (cloud.height, cloud.width, cloud.point_step, cloud.row_step) == (1, 5, 14, 70)
    assert [(f.name, f.offset, f.datatype, f.count) for f in cloud.fields] == [
        ("x", 0, PointField.FLOAT32, 1),
        ("y", 4, PointField.FLOAT32, 1),
        ("z", 8, PointField.FLOAT32, 1),
        ("intensity", 12, PointField.UINT16, 1),
    ]
    assert cloud.is_dense and np.shares_memory(cloud.data, points)
    back = pointcloud2_to_numpy(cloud)
    assert back.shape == (5,) and np.shares_memory(back, cloud.data)
    assert back["x"].tolist() == [0, 1, 2, 3, 4] and set(back["intensity"].tolist()) == {7}


def test_pointcloud_with_padding_and_organized_layout() -> None:
    fields = [
        PointField(name="x", offset=0, datatype=PointField.FLOAT32, count=1),
        PointField(name="rgb", offset=16, datatype=PointField.UINT32, count=1),
        PointField(name="normal", offset=4, datatype=PointField.FLOAT32, count=3),
    ]
    raw = np.zeros((2, 3, 8), np.float32)
    raw[..., 0] = np.arange(6).reshape(2, 3)
    raw[..., 1:4] = 0.5
    raw[..., 4].view(np.uint32)[...] = 0xFF0000
    cloud = PointCloud2(
        height=2,
        width=3,
        fields=fields,
        point_step=32,
        row_step=96,
        data=raw.reshape(-1).view(np.uint8),
    )
    points = pointcloud2_to_numpy(cloud)
    assert points.shape == (2, 3) and np.shares_memory(points, cloud.data)
    assert points["x"].tolist() == [[0, 1, 2], [3, 4, 5]]
    assert points["normal"].shape == (2, 3, 3) and points["rgb"][1, 2] == 0xFF0000
    again = numpy_to_pointcloud2(points)
    assert (again.height, again.width) == (2, 3)
    assert {f.name: f.count for f in again.fields}["normal"] == 3
    assert np.array_equal(pointcloud2_to_numpy(again)["x"], points["x"])


def test_pointcloud_errors() -> None:
    with pytest.raises(InterfaceError):
        numpy_to_pointcloud2(np.zeros(3, np.float32))
    cloud = PointCloud2(
        height=1,
        width=4,
        fields=[PointField(name="x", offset=0, datatype=7, count=1)],
        point_step=4,
        row_step=16,
        data=[0] * 8,
    )
    with pytest.raises(InterfaceError, match="bytes"):
        pointcloud2_to_numpy(cloud)
