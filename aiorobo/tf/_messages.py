"""Conversions between tf's plain values and ROS messages: times, durations, and
``geometry_msgs/TransformStamped`` built fast.

A lookup returns a sealed ``TransformStamped`` (read-only, as every received message in
aiorobo; ``msg.model_copy()`` gives a mutable one). It is built by the message layer's sealed
factories from the buffer's own floats and frame ids, as a decoder builds one: about six
times cheaper than validating six nested pydantic models, and 1.7x cheaper than packing
its CDR bytes and decoding them.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from aiorobo._message import sealed_factory
from aiorobo.tf._errors import InvalidArgument
from aiorobo.tf._math import Pose7

__all__ = [
    "checked_pose",
    "pose_of",
    "stamp_ns",
    "timeout_seconds",
    "to_ns",
    "transform_stamped",
    "trusted_transform_stamped",
]

_NS = 1_000_000_000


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
    kind = type(timeout)
    if kind is float or kind is int:  # the usual case, before any attribute probe
        if timeout >= 0:  # (False for NaN)
            return float(timeout)
    elif timeout is None:
        return 0.0
    sec = getattr(timeout, "sec", None)
    if sec is not None:
        return int(sec) + int(timeout.nanosec) / _NS
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or timeout != timeout:
        raise InvalidArgument(f"a timeout is seconds (a number) or a Duration, not {timeout!r}")
    if timeout < 0:
        raise InvalidArgument(f"a timeout cannot be negative: {timeout!r}")
    return float(timeout)


class _Factories:
    """The sealed factories of TransformStamped and its five nested types (built once)."""

    __slots__ = ("header", "quaternion", "stamp", "transform", "transform_stamped", "vector3")

    def __init__(self) -> None:
        from aiorobo._msgs.builtin_interfaces.msg import Time
        from interfaces.geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
        from interfaces.std_msgs.msg import Header

        self.stamp = sealed_factory(Time)
        self.header = sealed_factory(Header)
        self.vector3 = sealed_factory(Vector3)
        self.quaternion = sealed_factory(Quaternion)
        self.transform = sealed_factory(Transform)
        self.transform_stamped = sealed_factory(TransformStamped)


_factories: _Factories | None = None


def checked_pose(pose: Iterable[float], time_ns: int, frame_id: str, child_frame_id: str) -> Pose7:
    """``pose`` as seven Python floats, after checking the values that go with it: two string
    frame ids and a time in integer nanoseconds >= 0 (InvalidArgument otherwise)."""
    if not isinstance(frame_id, str) or not isinstance(child_frame_id, str):
        raise InvalidArgument(f"frame ids are strings, not {frame_id!r} and {child_frame_id!r}")
    if isinstance(time_ns, bool) or not isinstance(time_ns, int) or time_ns < 0:
        raise InvalidArgument(f"a time is integer nanoseconds >= 0, not {time_ns!r}")
    try:
        values = tuple(map(float, pose))
    except (TypeError, ValueError) as error:
        raise InvalidArgument(f"a pose is seven numbers, not {pose!r}") from error
    if len(values) != 7:
        raise InvalidArgument(f"a pose is seven numbers (tx ty tz qx qy qz qw), not {pose!r}")
    return values  # type: ignore[return-value]


def transform_stamped(
    pose: Iterable[float], time_ns: int, frame_id: str, child_frame_id: str
) -> Any:
    """A sealed ``geometry_msgs/TransformStamped`` of ``pose`` (child in frame) at a time
    (integer nanoseconds); InvalidArgument for anything else than seven numbers, two strings
    and a time >= 0."""
    values = checked_pose(pose, time_ns, frame_id, child_frame_id)
    return trusted_transform_stamped(values, time_ns, frame_id, child_frame_id)


def trusted_transform_stamped(pose: Pose7, time_ns: int, frame_id: str, child_frame_id: str) -> Any:
    """:func:`transform_stamped` for the buffer's own values, unchecked: ``pose`` holds seven
    floats, the frame ids are strings and the time is integer nanoseconds >= 0 (validated on
    the way in), so the six messages are built by their sealed factories, as a decoder
    builds them."""
    global _factories
    f = _factories or _Factories()
    _factories = f
    x, y, z, qx, qy, qz, qw = pose
    sec, nanosec = divmod(time_ns, _NS)
    return f.transform_stamped(
        {
            "header": f.header(
                {"stamp": f.stamp({"sec": sec, "nanosec": nanosec}), "frame_id": frame_id}
            ),
            "child_frame_id": child_frame_id,
            "transform": f.transform(
                {
                    "translation": f.vector3({"x": x, "y": y, "z": z}),
                    "rotation": f.quaternion({"x": qx, "y": qy, "z": qz, "w": qw}),
                }
            ),
        }
    )


def pose_of(transform: Any) -> Pose7:
    """The 7-tuple of a ``geometry_msgs/Transform``."""
    v = transform.translation
    q = transform.rotation
    return (v.x, v.y, v.z, q.x, q.y, q.z, q.w)
