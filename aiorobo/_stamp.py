"""Time/Duration arithmetic, mixed into the generated ``builtin_interfaces`` classes.

The code generator makes ``builtin_interfaces/msg/Time`` a subclass of :class:`TimeMixin` and
``Duration`` one of :class:`DurationMixin` (through :mod:`aiorobo.codegen.runtime`), so they
have ``to_seconds()``, ``from_seconds()``, ``nanoseconds``, datetime/timedelta conversions,
``+``, ``-`` and ordering. This module knows no generated class: ``Time - Time`` finds the
``Duration`` of the Time's own interface package (each generated Duration registers itself
when its class is created).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from typing import Self

__all__ = ["DurationMixin", "TimeMixin"]

_TIME_TYPE = "builtin_interfaces/msg/Time"
_DURATION_TYPE = "builtin_interfaces/msg/Duration"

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
            duration = _duration_of(type(self))
            return duration.from_nanoseconds(self.nanoseconds - other.nanoseconds)
        return NotImplemented


class DurationMixin(_StampMixin):
    """Helpers of ``builtin_interfaces/msg/Duration`` (negative: ``sec < 0``, ``nanosec >= 0``)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("__ros_type__") == _DURATION_TYPE:
            _DURATIONS[_package_of(cls)] = cls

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


#: the generated Duration class of each interface package (its module's package)
_DURATIONS: dict[str, type[DurationMixin]] = {}


def _package_of(cls: type) -> str:
    return cls.__module__.rpartition(".")[0]


def _duration_of(time_cls: type) -> type[DurationMixin]:
    """The Duration beside the generated Time that ``time_cls`` is (or derives from)."""
    for klass in time_cls.__mro__:
        if klass.__dict__.get("__ros_type__") != _TIME_TYPE:
            continue
        package = _package_of(klass)
        if package not in _DURATIONS:  # not imported yet: its package imports it lazily
            with contextlib.suppress(ImportError, AttributeError):
                importlib.import_module(package).Duration  # noqa: B018
        if package in _DURATIONS:
            return _DURATIONS[package]
    if _DURATIONS:
        return next(reversed(_DURATIONS.values()))
    raise TypeError(f"no builtin_interfaces/msg/Duration class is known for {time_cls.__name__}")
