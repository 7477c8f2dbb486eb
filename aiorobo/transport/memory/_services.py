"""Services in one process: requests and replies handed over by reference.

A client hands each request straight to one matched server (the first one matched) and waits
on an event for its answer; in ``memory+cdr`` mode requests and responses are round-tripped
through the codecs of the endpoint spec. When a server closes, every request it holds fails at
once with :class:`~aiorobo.ServiceUnavailable`; when a call is cancelled, the server is told at
once (:attr:`~aiorobo.transport.IncomingRequest.on_withdrawn`).
"""

from __future__ import annotations

import time
from typing import Any

import anyio

from aiorobo._errors import ClosedError, ServiceError, ServiceUnavailable
from aiorobo._wakeups import set_counted, wait_counted
from aiorobo.transport import (
    ClientLink,
    Codec,
    EndpointSpec,
    IncomingRequest,
    LocalEndpoint,
    RequestContext,
    RequestHandler,
    ServiceLink,
)
from aiorobo.transport.memory._registry import Registry

__all__ = ["MemoryClient", "MemoryServer"]


def _round_trip(payload: Any, codec: Codec | None) -> Any:
    if codec is None:
        return payload
    return codec.decode(codec.encode(payload))


class _MemoryRequest(IncomingRequest):
    __slots__ = ("client", "context", "done", "error", "finished", "payload", "result", "server")

    def __init__(
        self, client: MemoryClient, server: MemoryServer, payload: Any, context: RequestContext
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
        set_counted(self.done)  # in flight until the caller runs

    def reply(self, payload: Any) -> None:
        if self.finished:
            return
        if self.client.registry.cdr:
            payload = _round_trip(payload, self.client.response_codec)
        self.result = payload
        self._finish()

    def reply_error(self, error_type: str, message: str) -> None:
        if not self.finished:
            self.error = ServiceError(error_type, message, service=self.server.info.name)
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


class MemoryServer(LocalEndpoint, ServiceLink):
    """A service server: clients hand it requests directly."""

    def __init__(self, registry: Registry, spec: EndpointSpec, handler: RequestHandler) -> None:
        super().__init__(spec.info, spec.on_event)
        self.registry = registry
        self.handler = handler
        self.pending: dict[_MemoryRequest, None] = {}  # insertion-ordered set
        self.closed = False

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.registry.withdraw(self)
        reason = f"the server of {self.info.name} went away before answering"
        for request in list(self.pending):
            request.reject(reason)


class MemoryClient(LocalEndpoint, ClientLink):
    """A service client: calls the first matched server."""

    def __init__(self, registry: Registry, spec: EndpointSpec) -> None:
        super().__init__(spec.info, spec.on_event)
        self.registry = registry
        self.request_codec = spec.request
        self.response_codec = spec.response
        self.pending: dict[int, _MemoryRequest] = {}
        self.closed = False

    def server_count(self) -> int:
        return self.matched_count()

    def pending_count(self) -> int:
        return len(self.pending)

    def _server(self) -> MemoryServer | None:
        for gid in self.matched:
            server = self.registry.local(gid)
            if isinstance(server, MemoryServer):
                return server
        return None

    async def request(self, payload: Any, sequence_number: int) -> Any:
        if self.closed:
            raise ClosedError(f"the client of {self.info.name} is closed")
        server = self._server()
        if server is None:
            raise ServiceUnavailable(f"no server for service {self.info.name}")
        if self.registry.cdr:
            payload = _round_trip(payload, self.request_codec)
        context = RequestContext(self.info.gid, sequence_number, time.time_ns())
        request = _MemoryRequest(self, server, payload, context)
        self.pending[sequence_number] = request
        server.pending[request] = None
        try:
            server.handler(request)
            await wait_counted(request.done)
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
            request.error = ClosedError(f"the client of {self.info.name} was closed")
            set_counted(request.done)
        self.registry.withdraw(self)
