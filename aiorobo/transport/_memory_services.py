"""Services on the in-process transport: requests and replies handed over by reference.

A client hands each request straight to one matched server (the first one created) and waits
on an event for its answer; in ``memory+cdr`` mode requests and responses are round-tripped
through the codec. When a server closes, every request it holds fails at once with
:class:`~aiorobo.ServiceUnavailable`; when a call is cancelled, the server is told at once
(:attr:`IncomingRequest.on_withdrawn`).
"""

from __future__ import annotations

import time
from collections import defaultdict
from typing import Any

import anyio

from aiorobo._errors import ClosedError, ServiceError, ServiceUnavailable
from aiorobo.transport._base import (
    ClientLink,
    EndpointSpec,
    IncomingRequest,
    IncompatibleType,
    Matched,
    RequestContext,
    RequestHandler,
    ServiceLink,
)
from aiorobo.transport._graph import GraphCache

__all__ = ["MemoryServices", "services_of"]


def _round_trip(payload: Any, msg_type: Any) -> Any:
    from aiorobo.codec import deserialize, serialize

    return deserialize(serialize(payload), msg_type)


class _MemoryRequest(IncomingRequest):
    __slots__ = ("client", "context", "done", "error", "finished", "payload", "result", "server")

    def __init__(
        self, client: _MemoryClient, server: _MemoryServer, payload: Any, context: RequestContext
    ) -> None:
        self.client = client
        self.server = server
        self.payload = payload
        self.context = context
        self.done = anyio.Event()
        self.result: Any = None
        self.error: Exception | None = None
        self.finished = False
        self.withdrawn = False
        self.on_withdrawn = None

    def _finish(self) -> None:
        self.finished = True
        self.server.pending.pop(self, None)
        self.done.set()

    def reply(self, payload: Any) -> None:
        if self.finished:
            return
        if self.client.cdr:
            payload = _round_trip(payload, self.client.spec.msg_type.Response)
        self.result = payload
        self._finish()

    def reply_error(self, error_type: str, message: str) -> None:
        if not self.finished:
            self.error = ServiceError(error_type, message, service=self.server.spec.info.name)
            self._finish()

    def reject(self, reason: str) -> None:
        if not self.finished:
            self.error = ServiceUnavailable(reason)
            self._finish()

    def withdraw(self) -> None:
        """The client gave up: forget the request and tell the server."""
        if self.finished:
            return
        self.finished = True
        self.withdrawn = True
        self.server.pending.pop(self, None)
        if self.on_withdrawn is not None:
            self.on_withdrawn()


class _MemoryServer(ServiceLink):
    def __init__(self, owner: MemoryServices, spec: EndpointSpec, handler: RequestHandler) -> None:
        self.owner = owner
        self.spec = spec
        self.handler = handler
        self.pending: dict[_MemoryRequest, None] = {}  # insertion-ordered set
        self.clients: list[_MemoryClient] = []

    def close(self) -> None:
        self.owner._remove_server(self)


class _MemoryClient(ClientLink):
    def __init__(self, owner: MemoryServices, spec: EndpointSpec, cdr: bool) -> None:
        self.owner = owner
        self.spec = spec
        self.cdr = cdr
        self.servers: list[_MemoryServer] = []
        self.pending: dict[int, _MemoryRequest] = {}
        self.closed = False

    def server_count(self) -> int:
        return len(self.servers)

    def pending_count(self) -> int:
        return len(self.pending)

    async def request(self, payload: Any, sequence_number: int) -> Any:
        if self.closed:
            raise ClosedError(f"the client of {self.spec.info.name} is closed")
        if not self.servers:
            raise ServiceUnavailable(f"no server for service {self.spec.info.name}")
        server = self.servers[0]
        if self.cdr:
            payload = _round_trip(payload, self.spec.msg_type.Request)
        context = RequestContext(self.spec.info.gid, sequence_number, time.time_ns())
        request = _MemoryRequest(self, server, payload, context)
        self.pending[sequence_number] = request
        server.pending[request] = None
        try:
            server.handler(request)
            await request.done.wait()
        finally:
            del self.pending[sequence_number]
            request.withdraw()
        if request.error is not None:
            raise request.error
        return request.result

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        for request in list(self.pending.values()):
            request.withdraw()
            request.error = ClosedError(f"the client of {self.spec.info.name} was closed")
            request.done.set()
        self.owner._remove_client(self)


class MemoryServices:
    """The servers and clients of one memory transport, matched by service name and type."""

    def __init__(self, graph: GraphCache, *, cdr: bool = False) -> None:
        self.graph = graph
        self.cdr = cdr
        self.servers: defaultdict[str, list[_MemoryServer]] = defaultdict(list)
        self.clients: defaultdict[str, list[_MemoryClient]] = defaultdict(list)

    def create_service(self, spec: EndpointSpec, handler: RequestHandler) -> ServiceLink:
        """A server for ``spec``, matched with the clients already there."""
        server = _MemoryServer(self, spec, handler)
        self.servers[spec.info.name].append(server)
        self.graph.add_endpoint(spec.info)
        for client in tuple(self.clients.get(spec.info.name, ())):
            self._match(server, client)
        return server

    def create_client(self, spec: EndpointSpec) -> ClientLink:
        """A client for ``spec``, matched with the servers already there."""
        client = _MemoryClient(self, spec, self.cdr)
        self.clients[spec.info.name].append(client)
        self.graph.add_endpoint(spec.info)
        for server in tuple(self.servers.get(spec.info.name, ())):
            self._match(server, client)
        return client

    def _match(self, server: _MemoryServer, client: _MemoryClient) -> None:
        s_info, c_info = server.spec.info, client.spec.info
        if s_info.type_name != c_info.type_name:
            server.spec.on_event(IncompatibleType(c_info, 1))
            client.spec.on_event(IncompatibleType(s_info, 1))
            return
        server.clients.append(client)
        client.servers.append(server)
        server.spec.on_event(Matched(len(server.clients), 1, c_info))
        client.spec.on_event(Matched(len(client.servers), 1, s_info))

    def _remove_server(self, server: _MemoryServer) -> None:
        peers = self.servers.get(server.spec.info.name, [])
        if server not in peers:
            return
        peers.remove(server)
        if not peers:
            del self.servers[server.spec.info.name]
        self.graph.remove_endpoint(server.spec.info.gid)
        for client in server.clients:
            client.servers.remove(server)
            client.spec.on_event(Matched(len(client.servers), -1, server.spec.info))
        server.clients.clear()
        reason = f"the server of {server.spec.info.name} went away before answering"
        for request in list(server.pending):
            request.reject(reason)

    def _remove_client(self, client: _MemoryClient) -> None:
        peers = self.clients.get(client.spec.info.name, [])
        if client not in peers:
            return
        peers.remove(client)
        if not peers:
            del self.clients[client.spec.info.name]
        self.graph.remove_endpoint(client.spec.info.gid)
        for server in client.servers:
            server.clients.remove(client)
            server.spec.on_event(Matched(len(server.clients), -1, client.spec.info))
        client.servers.clear()


def services_of(transport: Any) -> MemoryServices:
    """The service registry of a memory transport (created on first use)."""
    registry: MemoryServices | None = getattr(transport, "_memory_services", None)
    if registry is None:
        registry = MemoryServices(transport.graph, cdr=bool(transport.cdr))
        transport._memory_services = registry
    return registry
