"""Conversions: Time/Duration arithmetic, and numpy views of Image and PointCloud2 messages.

``builtin_interfaces/msg/Time`` and ``Duration`` are generated with :class:`TimeMixin` and
:class:`DurationMixin`, so they have ``to_seconds()``, ``from_seconds()``, ``nanoseconds``,
datetime/timedelta conversions, ``+``, ``-`` and ordering. :func:`image_to_numpy`,
:func:`numpy_to_image`, :func:`pointcloud2_to_numpy` and :func:`numpy_to_pointcloud2` convert
sensor messages without copying when the layout allows.
"""

from __future__ import annotations

import datetime as _dt
from typing import TYPE_CHECKING, Any

from aiorobo._convert_arrays import (
    IMAGE_ENCODINGS,
    image_to_numpy,
    numpy_to_image,
    numpy_to_pointcloud2,
    pointcloud2_to_numpy,
)

if TYPE_CHECKING:
    from typing import Self

__all__ = [
    "IMAGE_ENCODINGS",
    "DurationMixin",
    "TimeMixin",
    "image_to_numpy",
    "numpy_to_image",
    "numpy_to_pointcloud2",
    "pointcloud2_to_numpy",
]

_NS = 1_000_000_000
_EPOCH = _dt.datetime(1970, 1, 1, tzinfo=_dt.UTC)


class _StampMixin:
    """Shared by Time and Duration: ``sec`` (int32) + ``nanosec`` (uint32, < 1e9 once normal)."""

    if TYPE_CHECKING:
        sec: int
        nanosec: int

        def __init__(self, *, sec: int = ..., nanosec: int = ...) -> None: ...

    @property
    def nanoseconds(self) -> int:
        """The value as integer nanoseconds."""
        return self.sec * _NS + self.nanosec

    def to_nanoseconds(self) -> int:
        """The value as integer nanoseconds."""
        return self.sec * _NS + self.nanosec

    def to_seconds(self) -> float:
        """The value as float seconds."""
        return self.sec + self.nanosec / _NS

    @classmethod
    def from_nanoseconds(cls, nanoseconds: int) -> Self:
        """Build from integer nanoseconds (normalized: 0 <= nanosec < 1e9)."""
        sec, nanosec = divmod(int(nanoseconds), _NS)
        return cls(sec=sec, nanosec=nanosec)

    @classmethod
    def from_seconds(cls, seconds: float) -> Self:
        """Build from float seconds (rounded to the nearest nanosecond)."""
        return cls.from_nanoseconds(round(seconds * _NS))

    @classmethod
    def normalized(cls, sec: int = 0, nanosec: int = 0) -> Self:
        """Build from any ``sec``/``nanosec`` pair, carrying nanoseconds into seconds."""
        return cls.from_nanoseconds(sec * _NS + nanosec)

    def _other_ns(self, other: object) -> int | None:
        if isinstance(other, _StampMixin) and type(other) is type(self):
            return other.nanoseconds
        return None

    def __lt__(self, other: object) -> bool:
        ns = self._other_ns(other)
        if ns is None:
            return NotImplemented
        return self.nanoseconds < ns

    def __le__(self, other: object) -> bool:
        ns = self._other_ns(other)
        if ns is None:
            return NotImplemented
        return self.nanoseconds <= ns

    def __gt__(self, other: object) -> bool:
        ns = self._other_ns(other)
        if ns is None:
            return NotImplemented
        return self.nanoseconds > ns

    def __ge__(self, other: object) -> bool:
        ns = self._other_ns(other)
        if ns is None:
            return NotImplemented
        return self.nanoseconds >= ns


class TimeMixin(_StampMixin):
    """Helpers of ``builtin_interfaces/msg/Time`` (a point in time since the Unix epoch)."""

    def to_datetime(self) -> _dt.datetime:
        """An aware UTC datetime (microsecond resolution)."""
        return _EPOCH + _dt.timedelta(microseconds=self.nanoseconds // 1000)

    @classmethod
    def from_datetime(cls, when: _dt.datetime) -> Self:
        """From a datetime (a naive one is taken as UTC)."""
        if when.tzinfo is None:
            when = when.replace(tzinfo=_dt.UTC)
        delta = when - _EPOCH
        micros = (delta.days * 86_400 + delta.seconds) * 1_000_000 + delta.microseconds
        return cls.from_nanoseconds(micros * 1000)

    def __add__(self, other: object) -> Self:
        if isinstance(other, DurationMixin):
            return self.from_nanoseconds(self.nanoseconds + other.nanoseconds)
        return NotImplemented

    __radd__ = __add__

    def __sub__(self, other: object) -> Any:
        """``Time - Duration -> Time``; ``Time - Time -> Duration``."""
        if isinstance(other, DurationMixin):
            return self.from_nanoseconds(self.nanoseconds - other.nanoseconds)
        if isinstance(other, TimeMixin):
            duration = _duration_class(type(self))
            return duration.from_nanoseconds(self.nanoseconds - other.nanoseconds)
        return NotImplemented


class DurationMixin(_StampMixin):
    """Helpers of ``builtin_interfaces/msg/Duration`` (negative: ``sec < 0``, ``nanosec >= 0``)."""

    def to_timedelta(self) -> _dt.timedelta:
        """A timedelta (microsecond resolution)."""
        return _dt.timedelta(microseconds=self.nanoseconds // 1000)

    @classmethod
    def from_timedelta(cls, delta: _dt.timedelta) -> Self:
        """From a timedelta."""
        micros = (delta.days * 86_400 + delta.seconds) * 1_000_000 + delta.microseconds
        return cls.from_nanoseconds(micros * 1000)

    def __add__(self, other: object) -> Any:
        """``Duration + Duration -> Duration``; ``Duration + Time -> Time``."""
        if isinstance(other, DurationMixin):
            return self.from_nanoseconds(self.nanoseconds + other.nanoseconds)
        if isinstance(other, TimeMixin):
            return other.from_nanoseconds(self.nanoseconds + other.nanoseconds)
        return NotImplemented

    def __sub__(self, other: object) -> Self:
        if isinstance(other, DurationMixin):
            return self.from_nanoseconds(self.nanoseconds - other.nanoseconds)
        return NotImplemented

    def __neg__(self) -> Self:
        return self.from_nanoseconds(-self.nanoseconds)

    def __mul__(self, factor: float) -> Self:
        if isinstance(factor, int | float) and not isinstance(factor, bool):
            return self.from_nanoseconds(round(self.nanoseconds * factor))
        return NotImplemented

    __rmul__ = __mul__


def _duration_class(time_cls: type) -> Any:
    del time_cls
    from interfaces.builtin_interfaces.msg import Duration

    return Duration
