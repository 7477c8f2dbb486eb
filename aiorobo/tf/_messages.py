"""Conversions between tf's plain values and ROS messages: times, durations, and
``geometry_msgs/TransformStamped`` built fast.

A lookup returns a sealed ``TransformStamped`` (read-only, as every received message in
aiorobo; ``msg.model_copy()`` gives a mutable one). It is built by packing its CDR bytes and
decoding them with :func:`aiorobo.deserialize`: about five times cheaper than validating
six nested pydantic models, and it goes through the public codec only.
"""

from __future__ import annotations

import struct
from typing import Any

from aiorobo.codec import deserialize as _decode
from aiorobo.tf._errors import InvalidArgument
from aiorobo.tf._math import Pose7

__all__ = ["pose_of", "stamp_ns", "timeout_seconds", "to_ns", "transform_stamped"]

_NS = 1_000_000_000
_HEADER = b"\x00\x01\x00\x00"
_layouts: dict[tuple[str, str], tuple[struct.Struct, bytes]] = {}


def to_ns(time: Any) -> int:
    """A lookup time as integer nanoseconds: None (0: the latest), a
    ``builtin_interfaces/Time``, anything with ``nanoseconds``, or seconds as a number."""
    if time is None:
        return 0
    sec = getattr(time, "sec", None)
    if sec is not None:
        ns = sec * _NS + time.nanosec
        return ns if type(ns) is int else int(ns)
    nanoseconds = getattr(time, "nanoseconds", None)
    if nanoseconds is not None:
        return int(nanoseconds)
    if isinstance(time, bool) or not isinstance(time, (int, float)):
        raise InvalidArgument(
            f"a time is None, a builtin_interfaces/Time or seconds as a number, not {time!r}"
        )
    if time < 0 or time != time:
        raise InvalidArgument(f"a time cannot be negative or NaN: {time!r}")
    return round(time * _NS)


def stamp_ns(header: Any) -> int:
    """The stamp of a ``std_msgs/Header`` in nanoseconds."""
    stamp = header.stamp
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def timeout_seconds(timeout: Any) -> float:
    """A timeout as seconds: a number, or a ``builtin_interfaces/Duration``; None is 0."""
    if timeout is None:
        return 0.0
    sec = getattr(timeout, "sec", None)
    if sec is not None:
        return int(sec) + int(timeout.nanosec) / _NS
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or timeout != timeout:
        raise InvalidArgument(f"a timeout is seconds (a number) or a Duration, not {timeout!r}")
    if timeout < 0:
        raise InvalidArgument(f"a timeout cannot be negative: {timeout!r}")
    return float(timeout)


def _string(text: str, offset: int) -> bytes:
    data = text.encode()
    size = len(data) + 1
    out = struct.pack("<I", size) + data + b"\x00"
    end = offset + len(out)
    return out + b"\x00" * (-end % 4)


def _frames_layout(frame_id: str, child: str) -> tuple[struct.Struct, bytes]:
    """The packer of a whole TransformStamped for one frame pair, and the CDR bytes of the
    two frame ids (cached per pair): header, stamp, frame ids, then 7 doubles aligned to 8."""
    first = _string(frame_id, 8)
    second = _string(child, 8 + len(first))
    middle = first + second
    middle += b"\x00" * (-(8 + len(middle)) % 8)  # doubles align to 8 from the body's start
    layout = struct.Struct(f"<4siI{len(middle)}s7d"), middle
    if len(_layouts) > 4096:
        _layouts.clear()
    _layouts[frame_id, child] = layout
    return layout


def transform_stamped(pose: Pose7, time_ns: int, frame_id: str, child_frame_id: str) -> Any:
    """A sealed ``geometry_msgs/TransformStamped`` of ``pose`` (child in frame) at a time."""
    packer, middle = _layouts.get((frame_id, child_frame_id)) or _frames_layout(
        frame_id, child_frame_id
    )
    sec, nanosec = divmod(time_ns, _NS)
    cls = _TRANSFORM_STAMPED or _transform_stamped_class()
    return _decode(packer.pack(_HEADER, sec, nanosec, middle, *pose), cls)


def _transform_stamped_class() -> Any:
    global _TRANSFORM_STAMPED
    if _TRANSFORM_STAMPED is None:
        from interfaces.geometry_msgs.msg import TransformStamped

        _TRANSFORM_STAMPED = TransformStamped
    return _TRANSFORM_STAMPED


_TRANSFORM_STAMPED: Any = None


def pose_of(transform: Any) -> Pose7:
    """The 7-tuple of a ``geometry_msgs/Transform``."""
    v = transform.translation
    q = transform.rotation
    return (v.x, v.y, v.z, q.x, q.y, q.z, q.w)
