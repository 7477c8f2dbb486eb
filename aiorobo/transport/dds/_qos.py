"""aiorobo QoS <-> DDS QoS, as rmw_cyclonedds_cpp maps them.

Reliability, durability (with a durability service keeping the history for late joiners),
history and depth, deadline, lifespan and liveliness with its lease map one to one; the
writer does not dispose its instances when deleted; USER_DATA carries ``typehash=...;`` and
whatever else the endpoint adds. A KEEP_ALL reader is bounded by its depth (resource limits),
so that a full reader holds its reliable writers back.
"""

from __future__ import annotations

from typing import Any

from cyclonedds.core import Policy, Qos

from aiorobo.qos import Durability, History, Liveliness, QoS, Reliability
from aiorobo.qos import Policy as QoSPolicy

__all__ = ["POLICY_IDS", "from_dds_qos", "to_dds_qos"]

_NS = 1_000_000_000
#: how long a reliable KEEP_LAST writer's write() may block (it does not, in practice)
MAX_BLOCKING_NS = 10_000_000
#: DDS QoS policy ids, as incompatible-QoS statuses report them
POLICY_IDS = {
    2: QoSPolicy.DURABILITY,
    4: QoSPolicy.DEADLINE,
    8: QoSPolicy.LIVELINESS,
    11: QoSPolicy.RELIABILITY,
}


def _ns(seconds: float | None) -> int | None:
    return None if seconds is None else round(seconds * _NS)


def to_dds_qos(qos: QoS, *, user_data: bytes = b"", reader: bool = False) -> Qos:
    """The DDS QoS of an endpoint with aiorobo QoS ``qos``."""
    policies: list[Any] = [Policy.WriterDataLifecycle(autodispose=False)]
    keep_all = qos.history is History.KEEP_ALL
    if keep_all:
        policies.append(Policy.History.KeepAll)
        policies.append(Policy.ResourceLimits(qos.depth, -1, -1))
    else:
        policies.append(Policy.History.KeepLast(qos.depth))
    if qos.reliability is Reliability.RELIABLE:
        # a KEEP_ALL writer never blocks inside write(): a full reader makes it return at once
        # (the publisher then waits on the loop, without holding the GIL in DDS)
        blocking = 0 if keep_all and not reader else MAX_BLOCKING_NS
        policies.append(Policy.Reliability.Reliable(max_blocking_time=blocking))
    else:
        policies.append(Policy.Reliability.BestEffort)
    if qos.durability is Durability.TRANSIENT_LOCAL:
        policies.append(Policy.Durability.TransientLocal)
        history = Policy.History.KeepAll if keep_all else Policy.History.KeepLast(qos.depth)
        policies.append(Policy.DurabilityService(0, history, -1, -1, -1))
    else:
        policies.append(Policy.Durability.Volatile)
    deadline = _ns(qos.deadline)
    if deadline is not None:
        policies.append(Policy.Deadline(deadline))
    lifespan = _ns(qos.lifespan)
    if lifespan is not None:
        policies.append(Policy.Lifespan(lifespan))
    lease = _ns(qos.liveliness_lease_duration)
    lease_ns = -1 if lease is None else lease
    if lease_ns < 0:
        lease_ns = 0x7FFFFFFFFFFFFFFF  # DDS_INFINITY
    if qos.liveliness is Liveliness.MANUAL_BY_TOPIC:
        policies.append(Policy.Liveliness.ManualByTopic(lease_ns))
    else:
        policies.append(Policy.Liveliness.Automatic(lease_ns))
    if user_data:
        policies.append(Policy.Userdata(user_data))
    return Qos(*policies)


def _seconds(ns: int | None) -> float | None:
    if ns is None or ns <= 0 or ns >= 0x7FFFFFFFFFFFFFFF:
        return None
    return ns / _NS


def _get(qos: Qos, policy: Any) -> Any:
    try:
        return qos[policy]
    except (KeyError, ValueError, TypeError):
        return None


def from_dds_qos(qos: Qos | None) -> QoS:
    """aiorobo's view of a discovered endpoint's DDS QoS (what the graph shows)."""
    if qos is None:
        return QoS()
    history = _get(qos, Policy.History)
    depth = getattr(history, "depth", None)
    keep_all = history is not None and depth is None
    reliability = _get(qos, Policy.Reliability)
    durability = _get(qos, Policy.Durability)
    liveliness = _get(qos, Policy.Liveliness)
    deadline = _get(qos, Policy.Deadline)
    lifespan = _get(qos, Policy.Lifespan)
    best_effort = reliability is not None and "BestEffort" in type(reliability).__name__
    latched = durability is not None and "TransientLocal" in type(durability).__name__
    manual = liveliness is not None and "ManualByTopic" in type(liveliness).__name__
    return QoS(
        depth=max(1, int(depth or 10) if depth is not None and depth > 0 else 10),
        history=History.KEEP_ALL if keep_all else History.KEEP_LAST,
        reliability=Reliability.BEST_EFFORT if best_effort else Reliability.RELIABLE,
        durability=Durability.TRANSIENT_LOCAL if latched else Durability.VOLATILE,
        deadline=_seconds(getattr(deadline, "deadline", None)),
        lifespan=_seconds(getattr(lifespan, "lifespan", None)),
        liveliness=Liveliness.MANUAL_BY_TOPIC if manual else Liveliness.AUTOMATIC,
        liveliness_lease_duration=_seconds(getattr(liveliness, "lease_duration", None)),
    )
