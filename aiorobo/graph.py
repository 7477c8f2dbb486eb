"""The graph as a node sees it: nodes, topics and services with their types, endpoints with
their QoS, waiting for a match, and a stream of changes."""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable

import anyio

from aiorobo._channel import Channel
from aiorobo._errors import ClosedError
from aiorobo.transport._graph import (
    EndpointInfo,
    EndpointKind,
    GraphCache,
    GraphEvent,
    GraphEventKind,
    NodeInfo,
)

__all__ = ["EndpointInfo", "EndpointKind", "Graph", "GraphEvent", "GraphEventKind", "NodeInfo"]

_CHANGES_DEPTH = 1000


class Graph:
    """A read-only view of the graph of a node's context (``node.graph``): ``cache`` is the
    transport's graph, ``resolve`` expands names as the node does."""

    def __init__(self, cache: GraphCache, resolve: Callable[[str], str]) -> None:
        self._cache = cache
        self._resolve = resolve

    # -- nodes -------------------------------------------------------------------------------

    @property
    def connected(self) -> bool:
        """True when the transport reaches other processes (a Zenoh session with a router or
        a peer); False when it sees only this process. Always True in process."""
        return self._cache.reaches_others()

    def nodes(self) -> list[NodeInfo]:
        """Every node, sorted by fully qualified name."""
        return self._cache.nodes()

    def node_names(self) -> list[str]:
        """Fully qualified names of every node."""
        return [n.fqn for n in self.nodes()]

    # -- names and types ---------------------------------------------------------------------

    def _names_and_types(self, kinds: tuple[EndpointKind, ...]) -> dict[str, list[str]]:
        found: dict[str, set[str]] = {}
        for kind in kinds:
            for endpoint in self._cache.endpoints(kind):
                if endpoint.type_name:
                    found.setdefault(endpoint.name, set()).add(endpoint.type_name)
                else:
                    found.setdefault(endpoint.name, set())
        return {name: sorted(types) for name, types in sorted(found.items())}

    def topic_names_and_types(self) -> dict[str, list[str]]:
        """``{topic: [type names]}`` over every publisher and subscription."""
        return self._names_and_types((EndpointKind.PUBLISHER, EndpointKind.SUBSCRIPTION))

    def service_names_and_types(self) -> dict[str, list[str]]:
        """``{service: [type names]}`` over every server and client."""
        return self._names_and_types((EndpointKind.SERVICE, EndpointKind.CLIENT))

    # -- endpoints ---------------------------------------------------------------------------

    def publishers(self, topic: str) -> list[EndpointInfo]:
        """Publishers on ``topic`` (resolved like the node resolves names), with their QoS."""
        return list(self._cache.endpoints(EndpointKind.PUBLISHER, self._resolve(topic)))

    def subscriptions(self, topic: str) -> list[EndpointInfo]:
        """Subscriptions on ``topic``, with their QoS."""
        return list(self._cache.endpoints(EndpointKind.SUBSCRIPTION, self._resolve(topic)))

    def services(self, name: str) -> list[EndpointInfo]:
        """Servers of the service ``name``."""
        return list(self._cache.endpoints(EndpointKind.SERVICE, self._resolve(name)))

    def count_publishers(self, topic: str) -> int:
        """How many publishers ``topic`` has."""
        return len(self.publishers(topic))

    def count_subscribers(self, topic: str) -> int:
        """How many subscriptions ``topic`` has."""
        return len(self.subscriptions(topic))

    def endpoints_of_node(self, fqn: str) -> list[EndpointInfo]:
        """Every endpoint of the node with this fully qualified name."""
        return [e for e in self._cache.endpoints() if e.node_fqn == fqn]

    # -- waiting and changes -----------------------------------------------------------------

    async def wait_for_publishers(
        self, topic: str, count: int = 1, timeout: float | None = None
    ) -> bool:
        """Wait until ``topic`` has at least ``count`` publishers; False on timeout."""
        return await self._wait(lambda: self.count_publishers(topic) >= count, timeout)

    async def wait_for_subscribers(
        self, topic: str, count: int = 1, timeout: float | None = None
    ) -> bool:
        """Wait until ``topic`` has at least ``count`` subscriptions; False on timeout."""
        return await self._wait(lambda: self.count_subscribers(topic) >= count, timeout)

    async def wait_for_node(self, fqn: str, timeout: float | None = None) -> bool:
        """Wait until a node with this fully qualified name exists; False on timeout."""
        return await self._wait(lambda: fqn in self.node_names(), timeout)

    async def _wait(self, check: Callable[[], bool], timeout: float | None) -> bool:
        if check():
            return True
        changed = anyio.Event()
        holder = [changed]

        def on_change(_: GraphEvent) -> None:
            holder[0].set()

        remove = self._cache.add_listener(on_change)
        try:
            with anyio.move_on_after(timeout):
                while not check():
                    await holder[0].wait()
                    holder[0] = anyio.Event()
                return True
            return False
        finally:
            remove()

    def add_listener(self, callback: Callable[[GraphEvent], None]) -> Callable[[], None]:
        """Call ``callback(event)`` on every change of the graph, from the event loop, until
        the returned function is called."""
        return self._cache.add_listener(callback)

    def changes(self) -> AsyncIterator[GraphEvent]:
        """Every change from now on, as an async iterator (KEEP_LAST 1000 if not read)."""
        channel: Channel[GraphEvent] = Channel(_CHANGES_DEPTH)
        remove = self._cache.add_listener(channel.push)
        return self._iterate(channel, remove)

    async def _iterate(
        self, channel: Channel[GraphEvent], remove: Callable[[], None]
    ) -> AsyncIterator[GraphEvent]:
        try:
            while True:
                try:
                    yield await channel.get()
                except ClosedError:
                    return
        finally:
            remove()
