"""Quality of service: the profile, rclpy-like presets, and ROS 2's compatibility rules (pure).

A :class:`QoS` is frozen. Durations are seconds as floats (``None`` means infinite), and a
``datetime.timedelta`` is accepted too. An ``int`` given where a QoS is expected means
KEEP_LAST with that depth (see :func:`as_qos`).
"""

from __future__ import annotations

import dataclasses
import datetime
import enum
import math
from dataclasses import dataclass

from aiorobo._errors import QoSError

__all__ = [
    "Durability",
    "History",
    "Incompatibility",
    "Liveliness",
    "Policy",
    "QoS",
    "Reliability",
    "as_qos",
    "check_compatibility",
]


class History(enum.Enum):
    """How many messages a queue keeps."""

    KEEP_LAST = "keep_last"  #: the newest ``depth`` messages; older ones are dropped
    KEEP_ALL = "keep_all"  #: every message; the publisher waits for room (bounded by ``depth``)


class Reliability(enum.Enum):
    """Whether delivery is guaranteed."""

    RELIABLE = "reliable"
    BEST_EFFORT = "best_effort"


class Durability(enum.Enum):
    """Whether late subscribers receive earlier messages."""

    VOLATILE = "volatile"
    TRANSIENT_LOCAL = "transient_local"


class Liveliness(enum.Enum):
    """How a publisher shows that it is alive."""

    AUTOMATIC = "automatic"  #: alive while its node exists
    MANUAL_BY_TOPIC = "manual_by_topic"  #: alive while it publishes within its lease


class Policy(enum.Enum):
    """A QoS policy, as named in incompatible-QoS events."""

    RELIABILITY = "reliability"
    DURABILITY = "durability"
    DEADLINE = "deadline"
    LIVELINESS = "liveliness"
    LIVELINESS_LEASE_DURATION = "liveliness_lease_duration"


def _seconds(name: str, value: object) -> float | None:
    if value is None:
        return None
    if isinstance(value, datetime.timedelta):
        value = value.total_seconds()
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise QoSError(f"{name} must be a duration in seconds (float) or None, not {value!r}")
    seconds = float(value)
    if math.isnan(seconds) or seconds <= 0:
        raise QoSError(f"{name} must be a positive duration or None (infinite), not {value!r}")
    return None if math.isinf(seconds) else seconds


@dataclass(frozen=True, slots=True)
class QoS:
    """A quality-of-service profile, as in ROS 2 (rclpy's ``QoSProfile``).

    ``depth`` bounds every queue, KEEP_ALL included (memory is always bounded). Durations are
    seconds (``None``: infinite).
    """

    depth: int = 10
    history: History = History.KEEP_LAST
    reliability: Reliability = Reliability.RELIABLE
    durability: Durability = Durability.VOLATILE
    deadline: float | None = None
    lifespan: float | None = None
    liveliness: Liveliness = Liveliness.AUTOMATIC
    liveliness_lease_duration: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.depth, bool) or not isinstance(self.depth, int):
            raise QoSError(f"QoS depth must be an int >= 1, not {self.depth!r}")
        if self.depth < 1:
            raise QoSError(f"QoS depth must be >= 1, not {self.depth}")
        for name, enum_type in (
            ("history", History),
            ("reliability", Reliability),
            ("durability", Durability),
            ("liveliness", Liveliness),
        ):
            value = getattr(self, name)
            if not isinstance(value, enum_type):
                try:
                    value = enum_type(str(value).lower())
                except ValueError:
                    choices = ", ".join(m.name for m in enum_type)
                    raise QoSError(f"QoS {name} must be one of {choices}, not {value!r}") from None
                object.__setattr__(self, name, value)
        for name in ("deadline", "lifespan", "liveliness_lease_duration"):
            object.__setattr__(self, name, _seconds(name, getattr(self, name)))

    def replace(self, **changes: object) -> QoS:
        """A copy with some policies changed: ``qos.replace(depth=1)``."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    @property
    def keep_all(self) -> bool:
        """True under KEEP_ALL history."""
        return self.history is History.KEEP_ALL

    @classmethod
    def sensor_data(cls) -> QoS:
        """Best effort, KEEP_LAST 5: high-rate sensor streams (rclpy's qos_profile_sensor_data)."""
        return cls(depth=5, reliability=Reliability.BEST_EFFORT)

    @classmethod
    def services_default(cls) -> QoS:
        """Reliable, volatile, KEEP_LAST 10 (rmw_qos_profile_services_default)."""
        return cls(depth=10)

    @classmethod
    def parameters(cls) -> QoS:
        """Reliable, KEEP_LAST 1000 (rmw_qos_profile_parameters)."""
        return cls(depth=1000)

    @classmethod
    def parameter_events(cls) -> QoS:
        """Reliable, KEEP_LAST 1000 (rmw_qos_profile_parameter_events)."""
        return cls(depth=1000)

    @classmethod
    def system_default(cls) -> QoS:
        """Reliable, volatile, KEEP_LAST 10: what an rmw uses by default."""
        return cls()

    @classmethod
    def clock(cls) -> QoS:
        """Best effort, KEEP_LAST 1: the ``/clock`` topic (rclpy's ClockQoS)."""
        return cls(depth=1, reliability=Reliability.BEST_EFFORT)

    @classmethod
    def latched(cls, depth: int = 1) -> QoS:
        """Reliable, transient local: late subscribers get the last ``depth`` messages."""
        return cls(depth=depth, durability=Durability.TRANSIENT_LOCAL)

    def __repr__(self) -> str:
        parts = [f"depth={self.depth}"]
        for name in ("history", "reliability", "durability", "liveliness"):
            value = getattr(self, name)
            if value != getattr(_DEFAULT, name):
                parts.append(f"{name}={type(value).__name__}.{value.name}")
        for name in ("deadline", "lifespan", "liveliness_lease_duration"):
            if getattr(self, name) is not None:
                parts.append(f"{name}={getattr(self, name)!r}")
        return f"QoS({', '.join(parts)})"


_DEFAULT = QoS()


def as_qos(value: QoS | int | None, default: QoS | None = None) -> QoS:
    """Turn what users pass as ``qos=`` into a profile: an int is KEEP_LAST with that depth."""
    if value is None:
        return default if default is not None else _DEFAULT
    if isinstance(value, QoS):
        return value
    if isinstance(value, bool) or not isinstance(value, int):
        raise QoSError(f"qos must be a QoS profile or a queue depth (int), not {value!r}")
    return QoS(depth=value)


@dataclass(frozen=True, slots=True)
class Incompatibility:
    """Why an offered (publisher) profile cannot serve a requested (subscription) one."""

    policy: Policy
    reason: str


def _longer(offered: float | None, requested: float | None) -> bool:
    """True when the offered period is longer than the requested one (None is infinite)."""
    if requested is None:
        return False
    return offered is None or offered > requested


def check_compatibility(offered: QoS, requested: QoS) -> list[Incompatibility]:
    """ROS 2's rules (rmw_qos_profile_check_compatible): an empty list means compatible."""
    problems: list[Incompatibility] = []
    if offered.reliability is Reliability.BEST_EFFORT and (
        requested.reliability is Reliability.RELIABLE
    ):
        problems.append(
            Incompatibility(Policy.RELIABILITY, "best-effort publisher, reliable subscription")
        )
    if offered.durability is Durability.VOLATILE and (
        requested.durability is Durability.TRANSIENT_LOCAL
    ):
        problems.append(
            Incompatibility(Policy.DURABILITY, "volatile publisher, transient-local subscription")
        )
    if _longer(offered.deadline, requested.deadline):
        problems.append(
            Incompatibility(
                Policy.DEADLINE,
                f"publisher deadline {offered.deadline} s is longer than the subscription's "
                f"{requested.deadline} s",
            )
        )
    if offered.liveliness is Liveliness.AUTOMATIC and (
        requested.liveliness is Liveliness.MANUAL_BY_TOPIC
    ):
        problems.append(
            Incompatibility(Policy.LIVELINESS, "automatic publisher, manual-by-topic subscription")
        )
    if _longer(offered.liveliness_lease_duration, requested.liveliness_lease_duration):
        problems.append(
            Incompatibility(
                Policy.LIVELINESS_LEASE_DURATION,
                f"publisher lease {offered.liveliness_lease_duration} s is longer than the "
                f"subscription's {requested.liveliness_lease_duration} s",
            )
        )
    return problems
