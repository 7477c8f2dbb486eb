"""numpy views of sensor_msgs/Image and sensor_msgs/PointCloud2 (zero-copy where possible)."""

from __future__ import annotations

import sys
from typing import Any, Literal

import numpy as np

from aiorobo._errors import InterfaceError
from aiorobo._registry import get_interface

__all__ = [
    "IMAGE_ENCODINGS",
    "POINT_FIELD_DTYPES",
    "image_to_numpy",
    "numpy_to_image",
    "numpy_to_pointcloud2",
    "pointcloud2_to_numpy",
]

_IMAGE_NAMED: dict[str, tuple[str, int]] = {
    "mono8": ("u1", 1),
    "mono16": ("u2", 1),
    "rgb8": ("u1", 3),
    "bgr8": ("u1", 3),
    "rgba8": ("u1", 4),
    "bgra8": ("u1", 4),
    "rgb16": ("u2", 3),
    "bgr16": ("u2", 3),
    "rgba16": ("u2", 4),
    "bgra16": ("u2", 4),
    "yuv422": ("u1", 2),
    "uyvy": ("u1", 2),
    "yuyv": ("u1", 2),
    **{f"bayer_{p}8": ("u1", 1) for p in ("rggb", "bggr", "gbrg", "grbg")},
    **{f"bayer_{p}16": ("u2", 1) for p in ("rggb", "bggr", "gbrg", "grbg")},
}
_CV_DEPTHS = {
    "8U": "u1",
    "8S": "i1",
    "16U": "u2",
    "16S": "i2",
    "32S": "i4",
    "32F": "f4",
    "64F": "f8",
}

#: Image encoding -> (numpy element type code, channels).
IMAGE_ENCODINGS: dict[str, tuple[str, int]] = {
    **_IMAGE_NAMED,
    **{f"{d}C{c}": (code, c) for d, code in _CV_DEPTHS.items() for c in (1, 2, 3, 4)},
}

#: sensor_msgs/PointField datatype constant -> numpy type code.
POINT_FIELD_DTYPES: dict[int, str] = {
    1: "i1",
    2: "u1",
    3: "i2",
    4: "u2",
    5: "i4",
    6: "u4",
    7: "f4",
    8: "f8",
}
_POINT_FIELD_IDS = {v: k for k, v in POINT_FIELD_DTYPES.items()}
_LITTLE = sys.byteorder == "little"


def _encoding(encoding: str) -> tuple[str, int]:
    found = IMAGE_ENCODINGS.get(encoding) or IMAGE_ENCODINGS.get(encoding.lower())
    if found is None:
        known = ", ".join(sorted(_IMAGE_NAMED))
        raise InterfaceError(f"unsupported image encoding {encoding!r} (known: {known}, nUCc...)")
    return found


def _byte_buffer(data: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    return data if data.flags.c_contiguous else np.ascontiguousarray(data)


def image_to_numpy(img: Any) -> np.ndarray[Any, Any]:
    """The pixels of a ``sensor_msgs/msg/Image`` as an array viewing ``img.data`` (no copy).

    Shape ``(height, width)`` for one channel, else ``(height, width, channels)``; rows may be
    padded (``step`` larger than a row: the view is strided). A sealed message gives a
    read-only view.
    """
    code, channels = _encoding(img.encoding)
    dtype = np.dtype(code).newbyteorder(">" if img.is_bigendian else "<")
    height, width, step = int(img.height), int(img.width), int(img.step)
    row = width * channels * dtype.itemsize
    if step < row:
        raise InterfaceError(f"image step {step} is smaller than a row ({row} bytes)")
    data = _byte_buffer(img.data)
    needed = step * (height - 1) + row if height else 0
    if data.size < needed:
        raise InterfaceError(f"image data has {data.size} bytes, {needed} needed")
    shape: tuple[int, ...] = (height, width, channels)
    strides: tuple[int, ...] = (step, channels * dtype.itemsize, dtype.itemsize)
    if channels == 1:
        shape, strides = shape[:2], strides[:2]
    view: np.ndarray[Any, Any] = np.ndarray(shape, dtype=dtype, buffer=data, strides=strides)
    return view


def numpy_to_image(array: np.ndarray[Any, Any], encoding: str, header: Any = None) -> Any:
    """A ``sensor_msgs/msg/Image`` holding ``array``'s pixels (no copy for a contiguous array).

    ``array`` is ``(height, width)`` or ``(height, width, channels)`` with the element type the
    encoding implies (``rgb8``: uint8 x 3, ``32FC1``: float32, ...).
    """
    image = get_interface("sensor_msgs/msg/Image")
    code, channels = _encoding(encoding)
    array = np.asarray(array)
    if array.ndim == 2:
        array = array[:, :, None]
    if array.ndim != 3 or array.shape[2] != channels:
        raise InterfaceError(
            f"encoding {encoding!r} needs shape (height, width, {channels}), got {array.shape}"
        )
    if array.dtype.kind + str(array.dtype.itemsize) != code:
        raise InterfaceError(
            f"encoding {encoding!r} needs {np.dtype(code)} pixels, not {array.dtype}"
        )
    big = array.dtype.byteorder == ">" or (array.dtype.byteorder == "=" and not _LITTLE)
    contiguous = np.ascontiguousarray(array)
    height, width = contiguous.shape[:2]
    data = contiguous.reshape(-1).view(np.uint8)
    kwargs: dict[str, Any] = {} if header is None else {"header": header}
    return image(
        height=height,
        width=width,
        encoding=encoding,
        is_bigendian=int(big and array.dtype.itemsize > 1),
        step=width * channels * array.dtype.itemsize,
        data=data,
        **kwargs,
    )


def _cloud_dtype(cloud: Any) -> np.dtype[Any]:
    order: Literal["<", ">"] = ">" if cloud.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for f in cloud.fields:
        code = POINT_FIELD_DTYPES.get(int(f.datatype))
        if code is None:
            raise InterfaceError(f"point field {f.name!r} has unknown datatype {f.datatype}")
        base = np.dtype(code).newbyteorder(order)
        names.append(f.name)
        formats.append(base if int(f.count) <= 1 else np.dtype((base, (int(f.count),))))
        offsets.append(int(f.offset))
    spec = {
        "names": names,
        "formats": formats,
        "offsets": offsets,
        "itemsize": int(cloud.point_step),
    }
    return np.dtype(spec)  # type: ignore[call-overload, no-any-return]


def pointcloud2_to_numpy(cloud: Any) -> np.ndarray[Any, Any]:
    """The points of a ``sensor_msgs/msg/PointCloud2`` as a structured array viewing its data.

    Field names, types and offsets come from ``cloud.fields``; shape ``(width,)`` when
    ``height == 1``, else ``(height, width)``. No copy.
    """
    dtype = _cloud_dtype(cloud)
    height, width = int(cloud.height), int(cloud.width)
    point_step, row_step = int(cloud.point_step), int(cloud.row_step)
    if point_step * width > row_step and height > 1:
        raise InterfaceError(f"row_step {row_step} is smaller than width * point_step")
    data = _byte_buffer(cloud.data)
    needed = (row_step * (height - 1) + point_step * width) if height and width else 0
    if data.size < needed:
        raise InterfaceError(f"point cloud data has {data.size} bytes, {needed} needed")
    view: np.ndarray[Any, Any] = np.ndarray(
        (height, width), dtype=dtype, buffer=data, strides=(row_step, point_step)
    )
    return view[0] if height == 1 else view


def numpy_to_pointcloud2(
    points: np.ndarray[Any, Any], header: Any = None, *, is_dense: bool | None = None
) -> Any:
    """A ``sensor_msgs/msg/PointCloud2`` from a structured array (``(n,)`` or ``(h, w)``).

    Each named field of a supported numeric type becomes a PointField (sub-arrays set
    ``count``). ``is_dense`` defaults to "no NaN in any float field".
    """
    cloud, point_field = (
        get_interface("sensor_msgs/msg/PointCloud2"),
        get_interface("sensor_msgs/msg/PointField"),
    )
    points = np.asarray(points)
    if points.dtype.names is None or points.ndim not in (1, 2):
        raise InterfaceError("expected a 1-D or 2-D structured array (dtype with named fields)")
    fields, orders = [], set()
    for name in points.dtype.names:
        field_dtype, offset = points.dtype.fields[name][:2]  # type: ignore[index]
        base, count = field_dtype, 1
        if field_dtype.subdtype is not None:
            base, shape = field_dtype.subdtype
            count = int(np.prod(shape))
        datatype = _POINT_FIELD_IDS.get(base.kind + str(base.itemsize))
        if datatype is None:
            raise InterfaceError(f"field {name!r} has unsupported type {base}")
        if base.itemsize > 1:
            orders.add(base.byteorder if base.byteorder in "<>" else ("<" if _LITTLE else ">"))
        fields.append(point_field(name=name, offset=offset, datatype=datatype, count=count))
    if len(orders) > 1:
        raise InterfaceError("all fields of a point cloud must have the same byte order")
    height, width = (1, points.shape[0]) if points.ndim == 1 else points.shape
    if is_dense is None:
        is_dense = not any(
            np.isnan(points[n]).any()
            for n in points.dtype.names
            if points.dtype[n].base.kind == "f"
        )
    contiguous = np.ascontiguousarray(points)
    kwargs: dict[str, Any] = {} if header is None else {"header": header}
    return cloud(
        height=height,
        width=width,
        fields=fields,
        is_bigendian=orders == {">"},
        point_step=points.dtype.itemsize,
        row_step=points.dtype.itemsize * width,
        data=contiguous.reshape(-1).view(np.uint8),
        is_dense=bool(is_dense),
        **kwargs,
    )
