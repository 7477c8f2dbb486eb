"""Service servers and clients: the user-facing side of request/reply.

A :class:`ServiceServer` runs its handler for each request in the node's task group, at most
``concurrency`` at a time; further requests wait in a queue as deep as the service's QoS depth
and beyond that are refused: the caller gets :class:`~aiorobo.ServiceUnavailable` saying the
server is busy. A :class:`Client` may be used from many tasks at once; each call is matched to
its reply by sequence number, waits for a server within its timeout, and is withdrawn (its
handler cancelled on the server) when the calling task is cancelled or times out.
"""

from __future__ import annotations

import contextlib
import inspect
from collections import deque
from collections.abc import Callable
from typing import Any, Generic, Protocol, TypeVar

import anyio

from aiorobo._channel import Signal, fire_signal, new_signal, wait_signal
from aiorobo._endpoint import Endpoint, EndpointOwner, message_codec, type_name_of
from aiorobo._errors import ServiceTimeout, ServiceUnavailable
from aiorobo._message import Message
from aiorobo.events import (
    EndpointEvent,
    EndpointInfo,
    EndpointKind,
    IncompatibleQoS,
    IncompatibleType,
    Matched,
)
from aiorobo.qos import QoS
from aiorobo.transport import ClientLink, EndpointSpec, IncomingRequest, ServiceLink

__all__ = ["DEFAULT_CONCURRENCY", "Client", "ServiceServer", "ServiceType"]

S = TypeVar("S")
#: how long a call without a timeout waits for a server before it says so in the log
WAIT_NOTICE_S = 3.0
S_co = TypeVar("S_co", covariant=True)
Rq_co = TypeVar("Rq_co", covariant=True)
Rs_co = TypeVar("Rs_co", covariant=True)
Rq = TypeVar("Rq")
Rs = TypeVar("Rs")


class ServiceType(Protocol[Rq_co, Rs_co]):
    """What the typing of a client reads from a service type (every generated one, such as
    ``AddTwoInts``): its Request and Response classes."""

    @property
    def Request(self) -> type[Rq_co]:
        """The request message class."""
        ...

    @property
    def Response(self) -> type[Rs_co]:
        """The response message class."""
        ...


#: Requests a server handles at once unless ``concurrency=`` says otherwise.
DEFAULT_CONCURRENCY = 16

ServiceHandler = Callable[[Any], Any]


def _check_service_type(srv_type: Any) -> None:
    if not (
        isinstance(srv_type, type)
        and isinstance(getattr(srv_type, "Request", None), type)
        and isinstance(getattr(srv_type, "Response", None), type)
    ):
        raise TypeError(
            f"{srv_type!r} is not a service type: pass one such as "
            "interfaces.example_interfaces.srv.AddTwoInts"
        )


def _errortype_name_of(exc: BaseException) -> str:
    cls = type(exc)
    if cls.__module__ == "builtins":
        return cls.__qualname__
    return f"{cls.__module__}.{cls.__qualname__}"


def _service_spec(
    info: EndpointInfo,
    on_event: Callable[[EndpointEvent], None],
    srv: Any,
    reply_timeout: float | None = None,
) -> EndpointSpec:
    """What the transport needs of a server or client of ``srv``: codecs for both halves."""
    return EndpointSpec(
        info,
        on_event,
        request=message_codec(srv.Request),
        response=message_codec(srv.Response),
        reply_timeout=reply_timeout,
    )


class _Idle:
    """A worker waiting for a request (woken by ``signal``)."""

    __slots__ = ("request", "signal")

    def __init__(self) -> None:
        self.signal: Signal = new_signal()
        self.request: IncomingRequest | None = None


class ServiceServer(Endpoint, Generic[S]):
    """Answers the requests of one service with a handler (``node.create_service``).

    ``handler(request)`` is an ``async def`` (or a plain function, run on the event loop) that
    returns a ``Response``. If it raises, the caller gets :class:`~aiorobo.ServiceError` with
    the exception's type and message and the server keeps serving.
    """

    kind = EndpointKind.SERVICE

    def __init__(
        self,
        owner: EndpointOwner,
        srv_type: type[S],
        name: str,
        handler: ServiceHandler,
        qos: QoS,
        concurrency: int = DEFAULT_CONCURRENCY,
    ) -> None:
        _check_service_type(srv_type)
        if isinstance(concurrency, bool) or not isinstance(concurrency, int) or concurrency < 1:
            raise ValueError(f"concurrency must be an int >= 1, not {concurrency!r}")
        super().__init__(owner, srv_type, name, qos, type_name_of(srv_type))
        self.handler = handler
        self.concurrency = concurrency
        self.response_type: type[Message] = srv_type.Response  # type: ignore[attr-defined]
        self.served = 0
        self.failed = 0
        self.rejected = 0
        self._queue: deque[IncomingRequest] = deque()
        self._idle: list[_Idle] = []
        self._workers = 0
        self._running: dict[IncomingRequest, anyio.CancelScope] = {}
        self._link: ServiceLink = owner.transport.create_service(self._spec(), self._on_request)

    def _spec(self) -> EndpointSpec:
        return _service_spec(self.info, self._on_event, self.msg_type)

    @property
    def service_name(self) -> str:
        """The fully qualified service name."""
        return self.info.name

    # -- receiving ---------------------------------------------------------------------------

    def _on_request(self, request: IncomingRequest) -> None:
        if self._closed:
            request.reject(f"the server of {self.service_name} is closed")
            return
        request.on_withdrawn = lambda: self._withdraw(request)
        if self._idle:
            idle = self._idle.pop()
            idle.request = request
            fire_signal(idle.signal)  # in flight until the worker runs
        elif self._workers < self.concurrency:
            self._workers += 1
            self.owner.spawn_monitor(self._work(request), f"service {self.service_name}")
        elif len(self._queue) < self.qos.depth:
            self._queue.append(request)
        else:
            self.rejected += 1
            request.reject(
                f"the server of {self.service_name} is busy: {self.concurrency} requests "
                f"running and {self.qos.depth} queued (raise concurrency= or the QoS depth)"
            )

    def _withdraw(self, request: IncomingRequest) -> None:
        scope = self._running.get(request)
        if scope is not None:
            scope.cancel()
        else:
            with contextlib.suppress(ValueError):
                self._queue.remove(request)

    async def _work(self, request: IncomingRequest) -> None:
        """One worker: serve requests until none is left, then wait idle for the next.

        Its requests run in one cancel scope (not one each): withdrawing the request it serves,
        or closing the server, cancels that scope, and the worker goes on under a new one."""
        current: IncomingRequest | None = request
        idle: _Idle | None = None
        try:
            while current is not None:
                with anyio.CancelScope() as scope:
                    while current is not None:
                        await self._serve(current, scope)
                        current = None
                        if scope.cancel_called:  # (a handler that did not let it end)
                            break
                        if self._queue:
                            current = self._queue.popleft()
                            continue
                        if self._closed:
                            break
                        idle = _Idle()
                        self._idle.append(idle)
                        await wait_signal(idle.signal)
                        current, idle = idle.request, None
                if scope.cancel_called:  # the request in hand (if any) was withdrawn
                    current, idle = self._next_after_cancel(idle), None
        except BaseException:
            reason = f"the server of {self.service_name} is shutting down"
            if current is not None:
                current.reject(reason)
            if not self.owner.running:
                while self._queue:
                    self._queue.popleft().reject(reason)
            raise
        finally:
            self._workers -= 1
            if idle is not None and idle in self._idle:
                self._idle.remove(idle)

    def _next_after_cancel(self, idle: _Idle | None) -> IncomingRequest | None:
        """After a worker's scope was cancelled: the request it takes next, if any (the one
        handed to it while it was idle, else the first queued)."""
        if idle is not None:
            if idle.request is not None:
                return idle.request
            if idle in self._idle:
                self._idle.remove(idle)
        if self._queue and not self._closed:
            return self._queue.popleft()
        return None

    async def _serve(self, request: IncomingRequest, scope: anyio.CancelScope) -> None:
        """Run the handler for ``request`` under ``scope`` (its worker's) and answer."""
        if request.withdrawn:
            return
        self._running[request] = scope
        try:
            result = self.handler(request.payload)
            if inspect.isawaitable(result):
                result = await result
        except Exception as exc:
            self.failed += 1
            self.owner.logger.error(
                "service %s: handler %s raised %s: %s",
                self.service_name,
                getattr(self.handler, "__qualname__", "?"),
                type(exc).__name__,
                exc,
                exc_info=True,
            )
            request.reply_error(_errortype_name_of(exc), str(exc))
            return
        finally:
            del self._running[request]
        if scope.cancel_called:
            return  # withdrawn by the client (the handler ended anyway): nobody waits
        if not isinstance(result, self.response_type):
            self.failed += 1
            request.reply_error(
                "TypeError",
                f"handler of {self.service_name} returned {type(result).__name__}, "
                f"not {self.response_type.__name__}",
            )
            return
        result._seal()
        self.served += 1
        request.reply(result)

    def _state(self) -> dict[str, int]:
        """Internal tables' sizes (for tests and diagnostics)."""
        return {
            "queued": len(self._queue),
            "running": len(self._running),
            "workers": self._workers,
            "idle": len(self._idle),
        }

    def close(self) -> None:
        """Withdraw the server (also done when its node closes); callers waiting for an answer
        get ServiceUnavailable at once."""
        if self._closed:
            return
        self._close_events()
        reason = f"the server of {self.service_name} was closed"
        while self._queue:
            self._queue.popleft().reject(reason)
        for request, scope in list(self._running.items()):
            request.reject(reason)
            scope.cancel()
        self._link.close()
        for idle in self._idle:
            fire_signal(idle.signal)  # its request is None: the worker ends
        self.owner.forget(self)

    def __repr__(self) -> str:
        return f"<ServiceServer {self.service_name} [{self.info.type_name}]>"


class Client(Endpoint, Generic[S_co]):
    """Calls one service (``node.create_client``); safe to use from many tasks at once.

    ``Client[AddTwoInts]`` sends ``AddTwoInts.Request`` and returns ``AddTwoInts.Response``.
    """

    kind = EndpointKind.CLIENT

    def __init__(
        self,
        owner: EndpointOwner,
        srv_type: type[S_co],
        name: str,
        qos: QoS,
        *,
        reply_timeout: float | None = None,
    ) -> None:
        _check_service_type(srv_type)
        super().__init__(owner, srv_type, name, qos, type_name_of(srv_type))
        self.request_type: type[Message] = srv_type.Request  # type: ignore[attr-defined]
        self.reply_timeout = reply_timeout
        self._seq = 0
        self._server_event: anyio.Event | None = None
        self._noticed = False  # "waiting for a server" was logged
        self._link: ClientLink = owner.transport.create_client(self._spec())

    @property
    def service_name(self) -> str:
        """The fully qualified service name."""
        return self.info.name

    def _spec(self) -> EndpointSpec:
        return _service_spec(self.info, self._on_event, self.msg_type, self.reply_timeout)

    def service_is_ready(self) -> bool:
        """True when at least one server is matched."""
        return self._link.server_count() > 0

    async def wait_for_service(self, timeout: float | None = None) -> bool:
        """Wait until a server is matched; False if none appeared within ``timeout`` s."""
        with anyio.move_on_after(timeout):
            await self._wait_for_server()
            return True
        return False

    async def _wait_for_server(self) -> None:
        while self._link.server_count() == 0:
            self._check_open()
            if self._server_event is None:
                self._server_event = anyio.Event()
            await self._server_event.wait()

    async def _wait_for_server_with_notice(self) -> None:
        """Wait for a server with no time limit; after :data:`WAIT_NOTICE_S` without one, say
        once on the node's log what the call waits for (as ``wait_for_service`` users
        expect)."""
        with anyio.move_on_after(WAIT_NOTICE_S):
            await self._wait_for_server()
            return
        if not self._noticed:
            self._noticed = True
            self.owner.logger.info("waiting for a server on %s", self.service_name)
        await self._wait_for_server()

    def _matched_changed(self, event: EndpointEvent) -> None:
        if isinstance(event, Matched) and self._server_event is not None:
            self._server_event.set()
            self._server_event = None

    def _log_incompatible(self, event: IncompatibleQoS | IncompatibleType) -> None:
        why = f"another type ({event.remote.type_name})"
        if isinstance(event, IncompatibleType) and event.reason:
            why = event.reason
        self.owner.logger.warning(
            "client of %s found a server of node %s with %s; they do not connect",
            self.service_name,
            event.remote.node_fqn,
            why,
        )

    async def call(
        self: Client[ServiceType[Rq, Rs]], request: Rq, timeout: float | None = None
    ) -> Rs:
        """Send ``request`` and return the server's response.

        Waits for a server to appear first (within ``timeout``). Raises
        :class:`~aiorobo.ServiceTimeout` when a server was there but no answer came within
        ``timeout`` seconds, :class:`~aiorobo.ServiceUnavailable` when no server appeared in
        time or the server went away or was too busy, :class:`~aiorobo.ServiceError` when the
        handler raised, TypeError for a request of the wrong type. Cancelling the calling task
        withdraws the request (the handler is cancelled on the server).
        """
        if request.__class__ is not self.request_type and not isinstance(
            request, self.request_type
        ):
            raise TypeError(
                f"client of {self.service_name} sends {type_name_of(self.request_type)}, "
                f"not {type(request).__name__}"
            )
        self._check_open()
        request._seal()  # type: ignore[attr-defined]
        self._seq += 1
        seq = self._seq
        link = self._link
        if timeout is None:
            if link.server_count() == 0:
                await self._wait_for_server_with_notice()
            response: Rs = await link.request(request, seq)
            return response
        if link.server_count():  # a server is there: the link keeps the time limit
            try:
                answer: Rs = await link.request_within(request, seq, timeout)
            except ServiceTimeout:
                raise ServiceTimeout(
                    f"service {self.service_name} did not answer within {timeout} s"
                ) from None
            return answer
        sent = False
        with anyio.move_on_after(timeout):
            if link.server_count() == 0:
                await self._wait_for_server()
            sent = True
            late: Rs = await link.request(request, seq)
            return late
        if not sent:
            raise ServiceUnavailable(
                f"no server for service {self.service_name} appeared within {timeout} s"
            )
        raise ServiceTimeout(f"service {self.service_name} did not answer within {timeout} s")

    def _state(self) -> dict[str, int]:
        """Internal tables' sizes (for tests and diagnostics)."""
        return {"pending": self._link.pending_count()}

    def close(self) -> None:
        """Withdraw the client (also done when its node closes)."""
        if not self._closed:
            self._link.close()
            self._close_events()
            if self._server_event is not None:
                self._server_event.set()
            self.owner.forget(self)

    def __repr__(self) -> str:
        return f"<Client {self.service_name} [{self.info.type_name}]>"
