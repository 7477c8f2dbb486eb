"""Matching, written once: which endpoints connect, and the events that say so.

A transport keeps one :class:`Matcher` over its local endpoints (:class:`LocalEndpoint`) and
feeds it every endpoint that appears in or leaves its graph (local ones included: on the
memory transport every endpoint is local). Each local endpoint decides, by the transport's
:class:`MatchRules`, whether a counterpart on the same name is matched, and reports it through
its ``on_event``:

- the same type name and hash (or either side a raw endpoint of any type): matched, unless
  the rules find the QoS incompatible (:class:`~aiorobo.events.IncompatibleQoS`);
- another type name: :class:`~aiorobo.events.IncompatibleType`, "another type (...)";
- the same type name with another RIHS01 hash: :class:`~aiorobo.events.IncompatibleType`,
  "same type name, different definition (hash ...)".

Each refusal is reported once per remote endpoint. Two rule sets exist, because QoS
compatibility is a property of the transport, as in ROS 2:

- :data:`RMW_ZENOH_RULES` (memory and Zenoh): rmw_zenoh's "there are essentially no
  incompatible QoS settings": every publisher matches every subscription of the same type and
  hash (a BEST_EFFORT publisher reaches a RELIABLE subscription);
- :data:`DDS_RULES`: DDS's request-offered rules (:func:`aiorobo.qos.check_compatibility`):
  BEST_EFFORT writer vs RELIABLE reader, VOLATILE writer vs TRANSIENT_LOCAL reader, a longer
  deadline or lease, AUTOMATIC writer vs MANUAL_BY_TOPIC reader.

Nothing here knows a wire format; transports subclass :class:`LocalEndpoint` (or give it
hooks) to wire delivery when a match is made or undone.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from aiorobo.events import (
    EndpointEvent,
    EndpointInfo,
    EndpointKind,
    IncompatibleQoS,
    IncompatibleType,
    Matched,
)
from aiorobo.qos import Incompatibility, QoS, check_compatibility

__all__ = (
    "COUNTERPART",
    "DDS_RULES",
    "RMW_ZENOH_RULES",
    "LocalEndpoint",
    "MatchRules",
    "Matcher",
    "type_conflict",
)

#: the kind of endpoint each kind connects with
COUNTERPART = {
    EndpointKind.PUBLISHER: EndpointKind.SUBSCRIPTION,
    EndpointKind.SUBSCRIPTION: EndpointKind.PUBLISHER,
    EndpointKind.SERVICE: EndpointKind.CLIENT,
    EndpointKind.CLIENT: EndpointKind.SERVICE,
}


@dataclass(frozen=True, slots=True)
class MatchRules:
    """A transport's QoS matching rules.

    ``qos_check(offered, requested)`` lists why a publisher's QoS cannot serve a
    subscription's (empty: compatible); None when every QoS matches.
    """

    name: str
    qos_check: Callable[[QoS, QoS], list[Incompatibility]] | None = None

    def qos_problem(self, offered: QoS, requested: QoS) -> Incompatibility | None:
        """The first reason a publisher (``offered``) and a subscription (``requested``) do
        not match, or None."""
        if self.qos_check is None:
            return None
        problems = self.qos_check(offered, requested)
        return problems[0] if problems else None


#: rmw_zenoh's rule (memory follows it too): no QoS is incompatible.
RMW_ZENOH_RULES = MatchRules("rmw_zenoh")
#: DDS's request-offered rules: incompatible QoS is refused and reported.
DDS_RULES = MatchRules("dds", check_compatibility)


def type_conflict(mine: EndpointInfo, other: EndpointInfo) -> str | None:
    """Why two endpoints on one name cannot connect by type, or None when they can.

    A raw endpoint of any type (empty type name) connects with every type; a hash is compared
    only when both sides know theirs.
    """
    if not mine.type_name or not other.type_name:
        return None
    if mine.type_name != other.type_name:
        return f"another type ({other.type_name})"
    if mine.type_hash and other.type_hash and mine.type_hash != other.type_hash:
        return f"same type name, different definition (hash {other.type_hash})"
    return None


class LocalEndpoint:
    """One local endpoint's matching state.

    ``info`` is the endpoint as the graph shows it (its GID the one on the wire);
    ``on_event`` receives its events. Subclasses override :meth:`on_match` and
    :meth:`on_unmatch` to wire delivery; they run before the Matched event is reported.
    """

    def __init__(self, info: EndpointInfo, on_event: Callable[[EndpointEvent], None]) -> None:
        self.info = info
        self.on_event = on_event
        self.matched: dict[bytes, EndpointInfo] = {}
        #: GIDs of counterparts refused (incompatible QoS or type), reported once each
        self.refused: set[bytes] = set()
        self.incompatible_count = 0
        #: a publisher's last sequence number sent (subscriptions count losses from it)
        self.sent_seq = 0

    def matched_count(self) -> int:
        """How many counterpart endpoints are matched."""
        return len(self.matched)

    def on_match(self, other: EndpointInfo) -> None:
        """Hook: ``other`` was just matched."""

    def on_unmatch(self, other: EndpointInfo) -> None:
        """Hook: ``other`` was matched and went away."""

    def on_unmatched_all(self) -> None:
        """Hook: the last matched counterpart went away (clients fail pending calls)."""

    def consider(self, other: EndpointInfo, rules: MatchRules) -> None:
        """``other`` (a counterpart on the same name) appeared: match it, or refuse it with an
        event."""
        if other.gid in self.matched or other.gid in self.refused:
            return
        why = type_conflict(self.info, other)
        if why is not None:
            self._refuse(other)
            self.on_event(IncompatibleType(other, self.incompatible_count, why))
            return
        kind = self.info.kind
        if kind in (EndpointKind.PUBLISHER, EndpointKind.SUBSCRIPTION):
            pub, sub = (self.info, other) if kind is EndpointKind.PUBLISHER else (other, self.info)
            problem = rules.qos_problem(pub.qos, sub.qos)
            if problem is not None:
                self._refuse(other)
                self.on_event(
                    IncompatibleQoS(problem.policy, problem.reason, other, self.incompatible_count)
                )
                return
        self.matched[other.gid] = other
        self.on_match(other)
        self.on_event(Matched(len(self.matched), 1, other))

    def _refuse(self, other: EndpointInfo) -> None:
        self.refused.add(other.gid)
        self.incompatible_count += 1

    def forget(self, gid: bytes) -> None:
        """The endpoint ``gid`` went away."""
        self.refused.discard(gid)
        other = self.matched.pop(gid, None)
        if other is not None:
            self.on_unmatch(other)
            self.on_event(Matched(len(self.matched), -1, other))
            if not self.matched:
                self.on_unmatched_all()


class Matcher:
    """Local endpoints by name, matched by ``rules`` with every endpoint of the graph."""

    def __init__(self, rules: MatchRules = RMW_ZENOH_RULES) -> None:
        self.rules = rules
        self._local: defaultdict[str, list[LocalEndpoint]] = defaultdict(list)

    def add_local(self, endpoint: LocalEndpoint, existing: Iterable[EndpointInfo]) -> None:
        """Register ``endpoint``: the local counterparts consider it, then it considers the
        ``existing`` endpoints of the graph on its name."""
        self.appeared(endpoint.info)
        self._local[endpoint.info.name].append(endpoint)
        wanted = COUNTERPART[endpoint.info.kind]
        for other in list(existing):
            if other.kind is wanted and other.gid != endpoint.info.gid:
                endpoint.consider(other, self.rules)

    def remove_local(self, endpoint: LocalEndpoint) -> None:
        """Unregister ``endpoint`` (it forgets its matches silently; the others are told)."""
        peers = self._local.get(endpoint.info.name, [])
        if endpoint in peers:
            peers.remove(endpoint)
            if not peers:
                del self._local[endpoint.info.name]
        for other in list(endpoint.matched.values()):
            endpoint.on_unmatch(other)
        endpoint.matched.clear()
        self.vanished(endpoint.info)

    def appeared(self, info: EndpointInfo) -> None:
        """An endpoint joined the graph: every local counterpart considers it."""
        wanted = COUNTERPART[info.kind]
        for local in tuple(self._local.get(info.name, ())):
            if local.info.kind is wanted and local.info.gid != info.gid:
                local.consider(info, self.rules)

    def vanished(self, info: EndpointInfo) -> None:
        """An endpoint left the graph."""
        for local in tuple(self._local.get(info.name, ())):
            local.forget(info.gid)
