"""The QoS chunk of rmw_zenoh's liveliness tokens (pure).

Layout ``R:D:H,depth:DLs,DLns:LSs,LSns:LV,LLs,LLns``: decimal rmw enum values and integers,
each left empty when it equals rmw_zenoh's baseline (RELIABLE, VOLATILE, KEEP_LAST 42, infinite
durations, AUTOMATIC liveliness).
"""

from __future__ import annotations

from aiorobo.qos import Durability, History, Liveliness, QoS, Reliability

__all__ = ["BASELINE_DEPTH", "encode_qos", "parse_qos"]

BASELINE_DEPTH = 42
_INFINITE_SEC = 9223372036
_INFINITE_NSEC = 854775807
_NS = 1_000_000_000

_RELIABILITY = {Reliability.RELIABLE: 1, Reliability.BEST_EFFORT: 2}
_DURABILITY = {Durability.TRANSIENT_LOCAL: 1, Durability.VOLATILE: 2}
_HISTORY = {History.KEEP_LAST: 1, History.KEEP_ALL: 2}
_LIVELINESS = {Liveliness.AUTOMATIC: 1, Liveliness.MANUAL_BY_TOPIC: 3}


def _value(value: int, baseline: int) -> str:
    return "" if value == baseline else str(value)


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return ","
    sec, nsec = divmod(round(seconds * _NS), _NS)
    return f"{_value(sec, _INFINITE_SEC)},{_value(nsec, _INFINITE_NSEC)}"


def encode_qos(qos: QoS) -> str:
    """The token chunk for ``qos`` (rclcpp's default depth 10 gives ``::,10:,:,:,,``)."""
    return ":".join(
        (
            _value(_RELIABILITY[qos.reliability], 1),
            _value(_DURABILITY[qos.durability], 2),
            f"{_value(_HISTORY[qos.history], 1)},{_value(qos.depth, BASELINE_DEPTH)}",
            _duration(qos.deadline),
            _duration(qos.lifespan),
            f"{_value(_LIVELINESS[qos.liveliness], 1)}," + _duration(qos.liveliness_lease_duration),
        )
    )


def _int(text: str, default: int) -> int:
    return default if text == "" else int(text)


def _parse_duration(sec_text: str, nsec_text: str) -> float | None:
    sec = _int(sec_text, _INFINITE_SEC)
    nsec = _int(nsec_text, _INFINITE_NSEC)
    if sec < 0 or nsec < 0:
        raise ValueError("negative duration in a QoS chunk")
    if sec >= _INFINITE_SEC or (sec == 0 and nsec == 0):
        return None
    return sec + nsec / _NS


def parse_qos(chunk: str) -> QoS:
    """The QoS a token's chunk describes; raises ValueError when it is malformed.

    Unknown or "best available" enum values map to the closest aiorobo policy.
    """
    groups = chunk.split(":")
    if len(groups) != 6:
        raise ValueError(f"a QoS chunk has 6 ':' groups, not {len(groups)}: {chunk!r}")
    reliability, durability, history, deadline, lifespan, liveliness = groups
    history_kind, sep, depth_text = history.partition(",")
    dl = deadline.split(",")
    ls = lifespan.split(",")
    lv = liveliness.split(",")
    if not sep or len(dl) != 2 or len(ls) != 2 or len(lv) != 3:
        raise ValueError(f"malformed QoS chunk {chunk!r}")
    depth = _int(depth_text, BASELINE_DEPTH)
    return QoS(
        depth=depth if depth > 0 else BASELINE_DEPTH,
        history=History.KEEP_ALL if _int(history_kind, 1) == 2 else History.KEEP_LAST,
        reliability=(
            Reliability.RELIABLE if _int(reliability, 1) == 1 else Reliability.BEST_EFFORT
        ),
        durability=(
            Durability.TRANSIENT_LOCAL if _int(durability, 2) == 1 else Durability.VOLATILE
        ),
        deadline=_parse_duration(*dl),
        lifespan=_parse_duration(*ls),
        liveliness=(Liveliness.MANUAL_BY_TOPIC if _int(lv[0], 1) == 3 else Liveliness.AUTOMATIC),
        liveliness_lease_duration=_parse_duration(lv[1], lv[2]),
    )
