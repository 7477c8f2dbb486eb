"""The memory transport: every endpoint is local, in one graph, matched by one matcher."""

from __future__ import annotations

from aiorobo.events import NodeInfo
from aiorobo.transport import (
    ClientLink,
    EndpointSpec,
    LocalEndpoint,
    Matcher,
    PublisherLink,
    RequestHandler,
    ServiceLink,
    Sink,
    SubscriptionLink,
    Transport,
)
from aiorobo.transport.memory._services import MemoryClient, MemoryServer
from aiorobo.transport.memory._topics import MemoryPublisher, MemorySubscription

__all__ = ["MemoryTransport"]


class MemoryTransport(Transport):
    """Nodes of one process, matched directly; the default transport.

    ``cdr=True`` (``Context(transport="memory+cdr")``) serializes every published message and
    request once and delivers the decoded copy.
    """

    name = "memory"

    def __init__(self, *, cdr: bool = False) -> None:
        super().__init__()
        self.cdr = cdr
        self._matcher = Matcher(self.rules)
        self._locals: dict[bytes, LocalEndpoint] = {}

    @property
    def serializes(self) -> bool:  # type: ignore[override]
        return self.cdr

    def add_node(self, node: NodeInfo, key: object) -> None:
        self.graph.add_node(node, key)

    def remove_node(self, node: NodeInfo, key: object) -> None:
        self.graph.remove_node(node, key)

    # -- endpoints ----------------------------------------------------------------------------

    def local(self, gid: bytes) -> LocalEndpoint | None:
        """The endpoint with this GID, if it is still there."""
        return self._locals.get(gid)

    def register(self, endpoint: LocalEndpoint) -> None:
        """Put ``endpoint`` in the graph and match it with its counterparts."""
        info = endpoint.info
        self._locals[info.gid] = endpoint
        self.graph.add_endpoint(info)
        self._matcher.add_local(endpoint, self.graph.endpoints(name=info.name))

    def withdraw(self, endpoint: LocalEndpoint) -> bool:
        """Take ``endpoint`` out of the graph (its counterparts are told); False if it was
        withdrawn already."""
        gid = endpoint.info.gid
        if self._locals.pop(gid, None) is None:
            return False
        self.graph.remove_endpoint(gid)
        self._matcher.remove_local(endpoint)
        return True

    def create_publisher(self, spec: EndpointSpec) -> PublisherLink:
        publisher = MemoryPublisher(self, spec)
        self.register(publisher)
        return publisher

    def create_subscription(self, spec: EndpointSpec, sink: Sink) -> SubscriptionLink:
        subscription = MemorySubscription(self, spec, sink)
        self.register(subscription)
        return subscription

    def create_service(self, spec: EndpointSpec, handler: RequestHandler) -> ServiceLink:
        server = MemoryServer(self, spec, handler)
        self.register(server)
        return server

    def create_client(self, spec: EndpointSpec) -> ClientLink:
        client = MemoryClient(self, spec)
        self.register(client)
        return client
