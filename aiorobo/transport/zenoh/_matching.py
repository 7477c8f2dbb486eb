"""Matching local endpoints with every endpoint of the graph, as ROS 2 does (no zenoh import).

Zenoh itself never refuses a peer: types are in the key, QoS only in the liveliness tokens. So
each local endpoint decides from the graph which remote (or local) endpoints it is matched
with, emitting the same :class:`Matched`, :class:`IncompatibleQoS` and
:class:`IncompatibleType` events as the memory transport.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable

from aiorobo.qos import Incompatibility, check_compatibility
from aiorobo.transport._base import (
    EndpointSpec,
    IncompatibleQoS,
    IncompatibleType,
    Matched,
)
from aiorobo.transport._graph import EndpointInfo, EndpointKind

__all__ = ["COUNTERPART", "LocalEndpoint", "Matcher"]

#: the kind of endpoint each kind connects with
COUNTERPART = {
    EndpointKind.PUBLISHER: EndpointKind.SUBSCRIPTION,
    EndpointKind.SUBSCRIPTION: EndpointKind.PUBLISHER,
    EndpointKind.SERVICE: EndpointKind.CLIENT,
    EndpointKind.CLIENT: EndpointKind.SERVICE,
}


class LocalEndpoint:
    """A local endpoint's matching state. ``info`` carries the wire GID (from its token)."""

    def __init__(self, spec: EndpointSpec, info: EndpointInfo) -> None:
        self.spec = spec
        self.info = info
        self.matched: dict[bytes, EndpointInfo] = {}
        #: GIDs of publishers this subscription refuses (incompatible QoS or type)
        self.refused: set[bytes] = set()
        self.incompatible_count = 0
        #: a publisher's last sequence number sent (subscriptions count losses from it)
        self.sent_seq = 0

    def matched_count(self) -> int:
        """How many counterpart endpoints are matched."""
        return len(self.matched)

    def on_unmatched_all(self) -> None:
        """Called when the last matched counterpart went away (clients fail pending calls)."""

    def _types_differ(self, other: EndpointInfo) -> bool:
        mine = self.info
        if not mine.type_name or not other.type_name:
            return False  # a raw endpoint of any type
        if mine.type_name != other.type_name:
            return True
        return bool(mine.type_hash and other.type_hash and mine.type_hash != other.type_hash)

    def consider(self, other: EndpointInfo) -> None:
        """``other`` appeared: match it, or refuse it with an event."""
        if other.gid in self.matched or other.gid in self.refused:
            return
        if self._types_differ(other):
            self._refuse(other, None)
            return
        kind = self.info.kind
        if kind in (EndpointKind.PUBLISHER, EndpointKind.SUBSCRIPTION):
            pub, sub = (self.info, other) if kind is EndpointKind.PUBLISHER else (other, self.info)
            problems = check_compatibility(pub.qos, sub.qos)
            if problems:
                self._refuse(other, problems[0])
                return
        self.matched[other.gid] = other
        self.spec.on_event(Matched(len(self.matched), 1, other))

    def _refuse(self, other: EndpointInfo, problem: Incompatibility | None) -> None:
        self.refused.add(other.gid)
        self.incompatible_count += 1
        if problem is None:
            self.spec.on_event(IncompatibleType(other, self.incompatible_count))
        else:
            self.spec.on_event(
                IncompatibleQoS(problem.policy, problem.reason, other, self.incompatible_count)
            )

    def forget(self, gid: bytes) -> None:
        """The endpoint ``gid`` went away."""
        self.refused.discard(gid)
        other = self.matched.pop(gid, None)
        if other is not None:
            self.spec.on_event(Matched(len(self.matched), -1, other))
            if not self.matched:
                self.on_unmatched_all()


class Matcher:
    """Local endpoints by name; fed every endpoint that appears in or leaves the graph."""

    def __init__(self) -> None:
        self._local: defaultdict[str, list[LocalEndpoint]] = defaultdict(list)

    def add_local(self, endpoint: LocalEndpoint, existing: Iterable[EndpointInfo]) -> None:
        """Register ``endpoint`` and match it with ``existing`` endpoints of the graph."""
        self.appeared(endpoint.info)
        self._local[endpoint.info.name].append(endpoint)
        wanted = COUNTERPART[endpoint.info.kind]
        for other in list(existing):
            if other.kind is wanted and other.gid != endpoint.info.gid:
                endpoint.consider(other)

    def remove_local(self, endpoint: LocalEndpoint) -> None:
        """Unregister ``endpoint`` (the others forget it)."""
        peers = self._local.get(endpoint.info.name, [])
        if endpoint in peers:
            peers.remove(endpoint)
            if not peers:
                del self._local[endpoint.info.name]
        endpoint.matched.clear()
        self.vanished(endpoint.info)

    def appeared(self, info: EndpointInfo) -> None:
        """An endpoint joined the graph: every local counterpart considers it."""
        wanted = COUNTERPART[info.kind]
        for local in tuple(self._local.get(info.name, ())):
            if local.info.kind is wanted:
                local.consider(info)

    def vanished(self, info: EndpointInfo) -> None:
        """An endpoint left the graph."""
        for local in tuple(self._local.get(info.name, ())):
            local.forget(info.gid)
