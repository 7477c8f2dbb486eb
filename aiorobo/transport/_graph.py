"""The graph as a transport sees it: nodes and endpoints, and the changes between them.

Transports own a :class:`GraphCache` and keep it current (the memory transport directly, a
network transport from its discovery data); the public :mod:`aiorobo.graph` reads it. The
records (:class:`EndpointInfo`, :class:`NodeInfo`, :class:`EndpointKind`) live in
:mod:`aiorobo.events` and are re-exported here.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from aiorobo.events import EndpointInfo, EndpointKind, NodeInfo

__all__ = [
    "EndpointInfo",
    "EndpointKind",
    "GraphCache",
    "GraphEvent",
    "GraphEventKind",
    "NodeInfo",
]


class GraphEventKind(enum.Enum):
    """What changed in the graph."""

    NODE_ADDED = "node_added"
    NODE_REMOVED = "node_removed"
    ENDPOINT_ADDED = "endpoint_added"
    ENDPOINT_REMOVED = "endpoint_removed"


@dataclass(frozen=True, slots=True)
class GraphEvent:
    """One change: a node or an endpoint appeared or went away."""

    kind: GraphEventKind
    node: NodeInfo | None = None
    endpoint: EndpointInfo | None = None

    def __str__(self) -> str:
        what = self.endpoint if self.endpoint is not None else self.node
        if isinstance(what, EndpointInfo):
            return f"{self.kind.value}: {what.kind.value} {what.name} [{what.type_name}]"
        if isinstance(what, NodeInfo):
            return f"{self.kind.value}: {what.fqn}"
        return self.kind.value


GraphListener = Callable[[GraphEvent], None]


class GraphCache:
    """Nodes and endpoints keyed by identity, with synchronous change listeners."""

    def __init__(self) -> None:
        self._nodes: dict[tuple[str, str, object], NodeInfo] = {}
        self._endpoints: dict[bytes, EndpointInfo] = {}
        self._listeners: list[GraphListener] = []
        #: whether the transport reaches other processes (a network transport sets it)
        self.reaches_others: Callable[[], bool] = lambda: True

    # -- listeners ---------------------------------------------------------------------------

    def add_listener(self, listener: GraphListener) -> Callable[[], None]:
        """Call ``listener`` for every change from now on; returns a function that removes it."""
        self._listeners.append(listener)

        def remove() -> None:
            if listener in self._listeners:
                self._listeners.remove(listener)

        return remove

    def _emit(self, event: GraphEvent) -> None:
        for listener in tuple(self._listeners):
            listener(event)

    # -- updates -----------------------------------------------------------------------------

    def add_node(self, node: NodeInfo, key: object = None) -> None:
        """Record a node; ``key`` tells apart several nodes with the same name."""
        k = (node.namespace, node.name, key)
        if k not in self._nodes:
            self._nodes[k] = node
            self._emit(GraphEvent(GraphEventKind.NODE_ADDED, node=node))

    def remove_node(self, node: NodeInfo, key: object = None) -> None:
        """Forget a node (its endpoints are removed separately)."""
        if self._nodes.pop((node.namespace, node.name, key), None) is not None:
            self._emit(GraphEvent(GraphEventKind.NODE_REMOVED, node=node))

    def add_endpoint(self, endpoint: EndpointInfo) -> None:
        """Record an endpoint."""
        if endpoint.gid not in self._endpoints:
            self._endpoints[endpoint.gid] = endpoint
            self._emit(GraphEvent(GraphEventKind.ENDPOINT_ADDED, endpoint=endpoint))

    def remove_endpoint(self, gid: bytes) -> None:
        """Forget an endpoint by its GID."""
        endpoint = self._endpoints.pop(gid, None)
        if endpoint is not None:
            self._emit(GraphEvent(GraphEventKind.ENDPOINT_REMOVED, endpoint=endpoint))

    # -- queries -----------------------------------------------------------------------------

    def nodes(self) -> list[NodeInfo]:
        """Every node, sorted by fully qualified name."""
        return sorted(self._nodes.values(), key=lambda n: n.fqn)

    def endpoints(
        self, kind: EndpointKind | None = None, name: str | None = None
    ) -> Iterator[EndpointInfo]:
        """Endpoints, optionally of one kind and/or on one topic/service name."""
        for endpoint in self._endpoints.values():
            if (kind is None or endpoint.kind is kind) and (name is None or endpoint.name == name):
                yield endpoint

    def endpoint(self, gid: bytes) -> EndpointInfo | None:
        """The endpoint with this GID, if known."""
        return self._endpoints.get(gid)
