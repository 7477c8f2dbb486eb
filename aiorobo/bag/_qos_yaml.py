"""QoS profiles in rosbag2's YAML: the ``offered_qos_profiles`` channel metadata (pure).

rosbag2 (Jazzy, metadata version 9) writes policy names (``history: keep_last``); Humble and
Iron write integers (``history: 1``). Durations are ``{sec, nsec}``; infinite is
``9223372036/854775807`` (older bags: ``2147483647/4294967295``). Both styles are read.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import yaml

from aiorobo.qos import Durability, History, Liveliness, QoS, Reliability

__all__ = ["adapt_qos", "dump_qos_profiles", "parse_qos_profiles", "qos_to_dict"]

NS = 1_000_000_000
_INFINITE = (9223372036, 854775807)
_INFINITE_OLD = (2147483647, 4294967295)
# rmw enum values used by metadata versions <= 8
_HISTORY = {1: History.KEEP_LAST, 2: History.KEEP_ALL}
_RELIABILITY = {1: Reliability.RELIABLE, 2: Reliability.BEST_EFFORT}
_DURABILITY = {1: Durability.TRANSIENT_LOCAL, 2: Durability.VOLATILE}
_LIVELINESS = {1: Liveliness.AUTOMATIC, 3: Liveliness.MANUAL_BY_TOPIC}


def _duration(seconds: float | None) -> tuple[int, int]:
    if seconds is None:
        return _INFINITE
    sec, nsec = divmod(round(seconds * NS), NS)
    return sec, nsec


def qos_to_dict(qos: QoS) -> dict[str, Any]:
    """One profile as rosbag2 v9 writes it (policy names, ``{sec, nsec}`` durations)."""
    out: dict[str, Any] = {
        "history": qos.history.value,
        "depth": qos.depth,
        "reliability": qos.reliability.value,
        "durability": qos.durability.value,
    }
    for name in ("deadline", "lifespan"):
        sec, nsec = _duration(getattr(qos, name))
        out[name] = {"sec": sec, "nsec": nsec}
    out["liveliness"] = qos.liveliness.value
    sec, nsec = _duration(qos.liveliness_lease_duration)
    out["liveliness_lease_duration"] = {"sec": sec, "nsec": nsec}
    out["avoid_ros_namespace_conventions"] = False
    return out


def dump_qos_profiles(profiles: Sequence[QoS]) -> str:
    """The ``offered_qos_profiles`` string, in the block style rosbag2's yaml-cpp emits."""
    lines: list[str] = []
    for qos in profiles:
        first = True
        for key, value in qos_to_dict(qos).items():
            prefix = "- " if first else "  "
            first = False
            if isinstance(value, dict):
                lines.append(f"{prefix}{key}:")
                lines.extend(f"    {k}: {v}" for k, v in value.items())
            elif isinstance(value, bool):
                lines.append(f"{prefix}{key}: {'true' if value else 'false'}")
            else:
                lines.append(f"{prefix}{key}: {value}")
    return "\n".join(lines)


def _enum(value: Any, by_number: Mapping[int, Any], enum_type: Any, default: Any) -> Any:
    if isinstance(value, int) and not isinstance(value, bool):
        return by_number.get(value, default)
    try:
        return enum_type(str(value).lower())
    except ValueError:
        return default


def _seconds(value: Any) -> float | None:
    if not isinstance(value, Mapping):
        return None
    sec, nsec = int(value.get("sec", 0)), int(value.get("nsec", 0))
    if (sec, nsec) in (_INFINITE, _INFINITE_OLD) or (sec, nsec) == (0, 0):
        return None
    return sec + nsec / NS


def _profile(item: Mapping[str, Any]) -> QoS:
    depth = item.get("depth", 0)
    depth = depth if isinstance(depth, int) and depth > 0 else 1
    return QoS(
        depth=depth,
        history=_enum(item.get("history"), _HISTORY, History, History.KEEP_LAST),
        reliability=_enum(item.get("reliability"), _RELIABILITY, Reliability, Reliability.RELIABLE),
        durability=_enum(item.get("durability"), _DURABILITY, Durability, Durability.VOLATILE),
        deadline=_seconds(item.get("deadline")),
        lifespan=_seconds(item.get("lifespan")),
        liveliness=_enum(item.get("liveliness"), _LIVELINESS, Liveliness, Liveliness.AUTOMATIC),
        liveliness_lease_duration=_seconds(item.get("liveliness_lease_duration")),
    )


def parse_qos_profiles(text: str | Sequence[Mapping[str, Any]] | None) -> list[QoS]:
    """Profiles from rosbag2's YAML string (or an already loaded list); [] if empty/invalid."""
    if not text:
        return []
    items: Any = text
    if isinstance(text, str):
        try:
            items = yaml.safe_load(text)
        except yaml.YAMLError:
            return []
    if not isinstance(items, list):
        return []
    return [_profile(item) for item in items if isinstance(item, Mapping)]


def adapt_qos(offered: Sequence[QoS], depth: int) -> QoS:
    """A profile that matches every offered one, as rosbag2 adapts its subscriptions and
    playback publishers: reliable only if all are, transient local only if all are."""
    if not offered:
        return QoS(depth=depth)
    reliable = all(q.reliability is Reliability.RELIABLE for q in offered)
    latched = all(q.durability is Durability.TRANSIENT_LOCAL for q in offered)
    return QoS(
        depth=depth,
        reliability=Reliability.RELIABLE if reliable else Reliability.BEST_EFFORT,
        durability=Durability.TRANSIENT_LOCAL if latched else Durability.VOLATILE,
    )
