"""Per-frame storage of transforms to the parent, with tf2's rules (``TimeCache`` and
``StaticCache``).

A :class:`TimeCache` keeps the samples of one child frame, sorted by stamp (integer
nanoseconds). It refuses a sample older than the newest minus ``cache_time`` and a second
sample at a stamp it already has, and after each insertion drops what is older than the
newest minus ``cache_time``: the newest sample always stays. A :class:`StaticCache` holds one
sample that is valid at every time and never expires.

``get(time)`` returns ``(parent, pose)`` (interpolated between the samples around ``time``
when both have the same parent, else the older one), or ``None``; ``error(time)`` then says
why, in tf2's words. ``time == 0`` means the newest sample.
"""

from __future__ import annotations

import bisect
import enum
import math
from typing import Any

from aiorobo.tf._math import Pose7, compose

__all__ = ["Insert", "Sample", "Segment", "StaticCache", "TimeCache", "format_time", "segment"]

#: ``(parent frame, pose of the child in the parent)``
Sample = tuple[str, Pose7]

_NS = 1_000_000_000
_bisect = bisect.bisect_left
_acos = math.acos
_sin = math.sin


def format_time(ns: int) -> str:
    """A time as tf2 prints it: seconds, a dot, nine digits of nanoseconds."""
    sec, nsec = divmod(ns, _NS)
    return f"{sec}.{nsec:09d}"


#: The constants of the interpolation between two samples with the same parent: ``(t0,
#: 1 / (t1 - t0), x0, y0, z0, x1 - x0, y1 - y0, z1 - z0, qx0, qy0, qz0, qw0, qx1, qy1, qz1, qw1,
#: theta, 1 / sin(theta), sign / sin(theta), parent)``; theta 0 means "the same rotation"
Segment = tuple[Any, ...]


def segment(t0: int, t1: int, parent: str, a: Pose7, b: Pose7) -> Segment:
    """The interpolation constants from sample ``a`` at ``t0`` to ``b`` at ``t1`` (tf2's
    ``Quaternion::slerp``: the half angle between the rotations, normalized by their lengths,
    the shortest way round), computed once per segment so that a lookup only evaluates them."""
    ax, ay, az, x0, y0, z0, w0 = a
    bx, by, bz, x1, y1, z1, w1 = b
    d = (x0 * x1 + y0 * y1 + z0 * z1 + w0 * w1) / math.sqrt(
        (x0 * x0 + y0 * y0 + z0 * z0 + w0 * w0) * (x1 * x1 + y1 * y1 + z1 * z1 + w1 * w1)
    )
    sign = 1.0
    if d < 0.0:
        d = -d
        sign = -1.0
    if d >= 1.0:
        theta = inverse_sin = signed = 0.0
    else:
        theta = _acos(d)
        inverse_sin = 1.0 / _sin(theta)
        signed = sign * inverse_sin
    return (
        t0,
        1.0 / (t1 - t0),
        ax,
        ay,
        az,
        bx - ax,
        by - ay,
        bz - az,
        x0,
        y0,
        z0,
        w0,
        x1,
        y1,
        z1,
        w1,
        theta,
        inverse_sin,
        signed,
        parent,
    )


class Insert(enum.Enum):
    """What an insertion did."""

    STORED = "stored"
    OLD = "old"  #: older than the newest sample minus cache_time: refused
    REPEATED = "repeated"  #: a sample with this stamp exists: refused


class TimeCache:
    """The time series of one dynamic frame (see the module docstring)."""

    __slots__ = ("_segments", "_stamps", "_values", "max_ns")
    static = False

    def __init__(self, max_ns: int) -> None:
        self.max_ns = max_ns
        self._stamps: list[int] = []
        self._values: list[Sample] = []
        #: per sample, the segment from the previous sample to it (None for the first sample
        #: and where the parent changes: no interpolation across a parent change)
        self._segments: list[Segment | None] = []

    def __len__(self) -> int:
        return len(self._stamps)

    def _segment_to(self, i: int) -> Segment | None:
        if not i:
            return None
        parent, older = self._values[i - 1]
        newer_parent, newer = self._values[i]
        if parent != newer_parent:
            return None
        return segment(self._stamps[i - 1], self._stamps[i], parent, older, newer)

    def insert(self, stamp: int, parent: str, pose: Pose7) -> Insert:
        """Store one sample (tf2's ``insertData`` and ``pruneList``)."""
        stamps = self._stamps
        values = self._values
        if not stamps or stamp > stamps[-1]:  # the usual case: a newer sample
            if values and values[-1][0] == parent:
                self._segments.append(segment(stamps[-1], stamp, parent, values[-1][1], pose))
            else:
                self._segments.append(None)
            stamps.append(stamp)
            values.append((parent, pose))
            limit = stamp - self.max_ns
            if stamps[0] < limit:
                k = bisect.bisect_left(stamps, limit)
                del stamps[:k]
                del values[:k]
                del self._segments[:k]
                self._segments[0] = None
            return Insert.STORED
        if stamps[-1] > stamp + self.max_ns:
            return Insert.OLD
        i = bisect.bisect_left(stamps, stamp)
        if stamps[i] == stamp:
            return Insert.REPEATED
        stamps.insert(i, stamp)
        values.insert(i, (parent, pose))
        self._segments.insert(i, self._segment_to(i))
        self._segments[i + 1] = self._segment_to(i + 1)
        return Insert.STORED

    def get(self, time: int) -> Sample | None:
        """The sample at ``time`` (interpolated), the newest for 0, None when out of range."""
        return self.accumulate(time, None)

    def accumulate(self, time: int, inner: Pose7 | None) -> Sample | None:
        """``(parent, pose * inner)`` with the pose at ``time`` (``inner`` None: the pose
        alone), or None when :meth:`get` would return None. The lookup hot path: the
        interpolation (from the segment's precomputed constants) and the composition in one
        straight-line function."""
        stamps = self._stamps
        if time == 0:
            if not stamps:
                return None
            parent, pose = self._values[-1]
            return parent, pose if inner is None else compose(pose, inner)
        i = _bisect(stamps, time)
        if i == len(stamps):
            return None
        if stamps[i] == time:
            parent, pose = self._values[i]
            return parent, pose if inner is None else compose(pose, inner)
        if i == 0:
            return None
        constants = self._segments[i]
        if constants is None:  # the parent changed between the samples: the older one holds
            parent, older = self._values[i - 1]
            return parent, older if inner is None else compose(older, inner)
        (t0, k, ax, ay, az, dx, dy, dz, x0, y0, z0, w0, x1, y1, z1, w1, theta, a, b, parent) = (
            constants
        )
        r = (time - t0) * k  # k = 1 / (t1 - t0)
        if theta:
            p = _sin((1.0 - r) * theta) * a
            q = _sin(r * theta) * b
            qx = p * x0 + q * x1
            qy = p * y0 + q * y1
            qz = p * z0 + q * z1
            qw = p * w0 + q * w1
        else:
            qx, qy, qz, qw = x0, y0, z0, w0
        ax += dx * r
        ay += dy * r
        az += dz * r
        if inner is None:
            return parent, (ax, ay, az, qx, qy, qz, qw)
        bx, by, bz, rx, ry, rz, rw = inner
        tx = 2.0 * (qy * bz - qz * by)
        ty = 2.0 * (qz * bx - qx * bz)
        tz = 2.0 * (qx * by - qy * bx)
        return parent, (
            bx + qw * tx + (qy * tz - qz * ty) + ax,
            by + qw * ty + (qz * tx - qx * tz) + ay,
            bz + qw * tz + (qx * ty - qy * tx) + az,
            qw * rx + qx * rw + qy * rz - qz * ry,
            qw * ry - qx * rz + qy * rw + qz * rx,
            qw * rz + qx * ry - qy * rx + qz * rw,
            qw * rw - qx * rx - qy * ry - qz * rz,
        )

    def parent(self, time: int) -> str | None:
        """The parent at ``time`` (that of the older of the samples around it)."""
        stamps = self._stamps
        if time == 0:
            return self._values[-1][0] if stamps else None
        i = bisect.bisect_left(stamps, time)
        if i == len(stamps):
            return None
        if stamps[i] == time:
            return self._values[i][0]
        return self._values[i - 1][0] if i else None

    def error(self, time: int) -> str:
        """Why :meth:`get` returned None for ``time``, in tf2's words."""
        stamps = self._stamps
        if not stamps:
            return "Lookup would require extrapolation, the cache is empty"
        if len(stamps) == 1:
            return (
                f"Lookup would require extrapolation at time {format_time(time)}, "
                f"but only time {format_time(stamps[0])} is in the buffer"
            )
        if time > stamps[-1]:
            return (
                "Lookup would require extrapolation into the future.  Requested time "
                f"{format_time(time)} but the latest data is at time {format_time(stamps[-1])}"
            )
        return (
            "Lookup would require extrapolation into the past.  Requested time "
            f"{format_time(time)} but the earliest data is at time {format_time(stamps[0])}"
        )

    def latest(self) -> tuple[int, str]:
        """``(newest stamp, its parent)``; the cache is never empty once created."""
        return self._stamps[-1], self._values[-1][0]

    def latest_stamp(self) -> int:
        """The newest stamp."""
        return self._stamps[-1]

    def oldest_stamp(self) -> int:
        """The oldest stamp still stored."""
        return self._stamps[0]

    def clear(self) -> None:
        """Forget every sample."""
        self._stamps.clear()
        self._values.clear()
        self._segments.clear()


class StaticCache:
    """One static sample: valid at every time, never expires, replaced by the next one."""

    __slots__ = ("_sample", "stamp")
    static = True

    def __init__(self) -> None:
        self._sample: Sample | None = None
        self.stamp = 0

    def __len__(self) -> int:
        return 1 if self._sample is not None else 0

    def insert(self, stamp: int, parent: str, pose: Pose7) -> Insert:
        """Replace the sample."""
        self._sample = (parent, pose)
        self.stamp = stamp
        return Insert.STORED

    def get(self, time: int) -> Sample | None:
        """The sample, whatever the time."""
        return self._sample

    def accumulate(self, time: int, inner: Pose7 | None) -> Sample | None:
        """``(parent, pose * inner)`` whatever the time (see TimeCache.accumulate)."""
        sample = self._sample
        if sample is None or inner is None:
            return sample
        return sample[0], compose(sample[1], inner)

    def parent(self, time: int) -> str | None:
        """The parent, whatever the time."""
        return self._sample[0] if self._sample is not None else None

    def error(self, time: int) -> str:
        """Why :meth:`get` returned None (only after :meth:`clear`)."""
        return "Lookup would require extrapolation, the cache is empty"

    def latest(self) -> tuple[int, str]:
        """``(0, parent)``: a static frame does not limit the latest common time."""
        return 0, self._sample[0] if self._sample is not None else ""

    def latest_stamp(self) -> int:
        """0, as tf2's StaticCache reports."""
        return 0

    def oldest_stamp(self) -> int:
        """0, as tf2's StaticCache reports."""
        return 0

    def clear(self) -> None:
        """Forget the sample."""
        self._sample = None
