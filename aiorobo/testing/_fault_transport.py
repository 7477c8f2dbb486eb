"""A transport that delegates to another and lets a fault plane interfere.

``Context(transport=faults.transport())`` (or ``faults.context()``) gives a context a
:class:`FaultTransport`: a view of the plane's wrapped transport. Several views share one
wrapped transport, so that nodes of several contexts reach each other through it, and each
view keeps its own graph: a mirror of the wrapped transport's graph without the endpoints that
a partition puts out of its nodes' reach. A node's ``node.graph`` reads its context's view, so
each side of a partition sees the other side's nodes and endpoints go, with graph events, and
come back when the partition heals.
"""

from __future__ import annotations

from aiorobo.testing._fault_links import (
    FaultClient,
    FaultLink,
    FaultPublisher,
    FaultServer,
    FaultSubscription,
)
from aiorobo.testing._fault_protocols import PlaneProtocol
from aiorobo.transport import (
    ClientLink,
    EndpointSpec,
    MatchRules,
    PublisherLink,
    RequestHandler,
    ServiceLink,
    Sink,
    SubscriptionLink,
    Transport,
)
from aiorobo.transport._graph import GraphEvent, GraphEventKind, NodeInfo

__all__ = ["FaultTransport"]


class FaultTransport(Transport):
    """One context's view of a fault plane's wrapped transport (see the module docstring)."""

    name = "faults"

    def __init__(self, plane: PlaneProtocol) -> None:
        super().__init__()
        self.plane = plane
        self.inner: Transport = plane.inner
        self.name = f"faults+{self.inner.name}"  # type: ignore[misc]
        #: the nodes this view announced: key -> node
        self.local_nodes: dict[object, NodeInfo] = {}
        self.links: list[FaultLink] = []
        self._shown_nodes: dict[NodeInfo, int] = {}
        self._shown_endpoints: set[bytes] = set()
        self.graph.reaches_others = self.inner.graph.reaches_others

    @property
    def serializes(self) -> bool:  # type: ignore[override]
        return bool(self.inner.serializes)

    @property
    def rules(self) -> MatchRules:  # type: ignore[override]
        """The wrapped transport's matching rules."""
        return self.inner.rules

    async def start(self) -> None:
        await self.plane.view_started(self)

    async def aclose(self) -> None:
        await self.plane.view_closed(self)

    # -- nodes ------------------------------------------------------------------------------

    def local_fqns(self) -> set[str]:
        return {n.fqn for n in self.local_nodes.values()}

    def add_node(self, node: NodeInfo, key: object) -> None:
        self.local_nodes[key] = node
        if not self.plane.crashed(node.fqn):
            self.inner.add_node(node, key)
        self.plane.faults_changed()

    def remove_node(self, node: NodeInfo, key: object) -> None:
        if self.local_nodes.pop(key, None) is not None and not self.plane.crashed(node.fqn):
            self.inner.remove_node(node, key)
        self.plane.faults_changed()

    def crash_nodes(self, fqn: str, crashed: bool) -> None:
        """Withdraw (or announce again) the local nodes named ``fqn`` in the wrapped graph, and
        kill (or revive) their links."""
        for key, node in list(self.local_nodes.items()):
            if node.fqn == fqn:
                if crashed:
                    self.inner.remove_node(node, key)
                else:
                    self.inner.add_node(node, key)
        for link in list(self.links):
            if link.node == fqn:
                link.kill() if crashed else link.revive()

    # -- the graph mirror -------------------------------------------------------------------

    def visible(self, fqn: str) -> bool:
        """Whether this view's nodes can see node ``fqn``."""
        local = self.local_fqns()
        if fqn in local:
            return True
        return all(self.plane.reachable(mine, fqn) for mine in local)

    def on_inner_graph(self, event: GraphEvent) -> None:
        """A change in the wrapped graph: mirror it if this view can see it."""
        if event.kind in (GraphEventKind.NODE_ADDED, GraphEventKind.NODE_REMOVED):
            self.sync()
            return
        endpoint = event.endpoint
        if endpoint is None:
            return
        if event.kind is GraphEventKind.ENDPOINT_ADDED:
            if self.visible(endpoint.node_fqn) and endpoint.gid not in self._shown_endpoints:
                self._shown_endpoints.add(endpoint.gid)
                self.graph.add_endpoint(endpoint)
        elif endpoint.gid in self._shown_endpoints:
            self._shown_endpoints.discard(endpoint.gid)
            self.graph.remove_endpoint(endpoint.gid)

    def sync(self) -> None:
        """Bring the mirror in line with the wrapped graph and the faults in force."""
        wanted: dict[NodeInfo, int] = {}
        for node in self.inner.graph.nodes():
            if self.visible(node.fqn):
                wanted[node] = wanted.get(node, 0) + 1
        for node in list(self._shown_nodes):
            if node not in wanted:
                del self._shown_nodes[node]
                self.graph.remove_node(node, None)
        for node, count in wanted.items():
            if node not in self._shown_nodes:
                self.graph.add_node(node, None)
            self._shown_nodes[node] = count
        endpoints = {e.gid: e for e in self.inner.graph.endpoints() if self.visible(e.node_fqn)}
        for gid in list(self._shown_endpoints):
            if gid not in endpoints:
                self._shown_endpoints.discard(gid)
                self.graph.remove_endpoint(gid)
        for gid, endpoint in endpoints.items():
            if gid not in self._shown_endpoints:
                self._shown_endpoints.add(gid)
                self.graph.add_endpoint(endpoint)

    def refresh(self) -> None:
        """The faults in force changed: update the graph, the peers and the direct paths."""
        self.sync()
        for link in list(self.links):
            link.peers.refresh()
            if isinstance(link, FaultPublisher):
                link.refresh_direct()
            elif isinstance(link, FaultClient) and link.servers_gone():
                link.cut_calls("a partition cut it off from every server")

    # -- endpoints --------------------------------------------------------------------------

    def _add(self, link: FaultLink) -> FaultLink:
        self.links.append(link)
        self.plane.link_added(link)
        return link

    def forget(self, link: FaultLink) -> None:
        """A link was closed by the runtime."""
        if link in self.links:
            self.links.remove(link)

    def create_publisher(self, spec: EndpointSpec) -> PublisherLink:
        link = FaultPublisher(self, spec)
        self._add(link)
        link.refresh_direct()
        return link

    def create_subscription(self, spec: EndpointSpec, sink: Sink) -> SubscriptionLink:
        link = FaultSubscription(self, spec, sink)
        self._add(link)
        return link

    def create_service(self, spec: EndpointSpec, handler: RequestHandler) -> ServiceLink:
        link = FaultServer(self, spec, handler)
        self._add(link)
        return link

    def create_client(self, spec: EndpointSpec) -> ClientLink:
        link = FaultClient(self, spec)
        self._add(link)
        return link

    def __repr__(self) -> str:
        return f"<FaultTransport over {self.inner.name}: {len(self.links)} links>"
