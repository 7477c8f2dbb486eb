"""Services over Zenoh as rmw_zenoh maps them: a server is a queryable on the service key, a
client a querier; request and reply carry the 33-byte attachment (the client's sequence
number and GID) and CDR payloads.

Errors travel as Zenoh error replies (which ROS 2 peers log and drop): ``E<type>\\n<message>``
when the handler raised, ``U<reason>`` when the server refused the request. Pending calls fail
with :class:`~aiorobo.ServiceUnavailable` as soon as the last server leaves the graph.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import anyio
import zenoh

from aiorobo._errors import ClosedError, ServiceError, ServiceTimeout, ServiceUnavailable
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
from aiorobo.transport.zenoh._attachment import (
    AttachmentError,
    pack_attachment,
    unpack_attachment,
)
from aiorobo.transport.zenoh._bridge import loop_scheduler
from aiorobo.transport.zenoh._polling import TIMED_OUT, first_reply
from aiorobo.transport.zenoh._pump import HandlerPump

if TYPE_CHECKING:
    from aiorobo.transport.zenoh._host import EndpointHost

__all__ = ["ZenohClient", "ZenohServer"]

_log = logging.getLogger("aiorobo.transport.zenoh")
#: what an unbounded reply timeout (``math.inf``) becomes for Zenoh's querier
_UNBOUNDED_S = 10.0**9
#: busy_poll servers: queries Zenoh holds for the loop (beyond, its receive thread waits)
QUERY_FIFO = 1024
#: busy_poll clients: calls of one client that may wait for their reply in a thread at once
#: (past the polling window; more wait for a thread)
REPLY_WAITERS = 64


def _drop(query: Any) -> None:
    query.drop()


def _cancel(token: Any) -> None:
    token.cancel()


def _codec_of(codec: Codec | None, what: str) -> Codec:
    if codec is None:
        raise TypeError(f"a service endpoint needs a {what} codec in its EndpointSpec")
    return codec


class _ZenohRequest(IncomingRequest):
    def __init__(
        self, server: ZenohServer, query: zenoh.Query, payload: Any, context: RequestContext
    ) -> None:
        self.server = server
        self.query: zenoh.Query | None = query
        self.payload = payload
        self.context = context
        self.withdrawn = False
        self.on_withdrawn = None

    def _finish(self) -> zenoh.Query | None:
        query, self.query = self.query, None
        self.server.pending.pop(self, None)
        return query

    def reply(self, payload: Any) -> None:
        query = self._finish()
        if query is None:
            return
        ctx = self.context
        attachment = pack_attachment(ctx.sequence_number, time.time_ns(), ctx.client_gid)
        try:
            query.reply(self.server.key, self.server.encode(payload), attachment=attachment)
        finally:
            _drop(query)

    def _error(self, text: str) -> None:
        query = self._finish()
        if query is not None:
            try:
                query.reply_err(text.encode())
            finally:
                _drop(query)

    def reply_error(self, error_type: str, message: str) -> None:
        self._error(f"E{error_type}\n{message}")

    def reject(self, reason: str) -> None:
        self._error(f"U{reason}")


class ZenohServer(ServiceLink):
    """A service server: a complete queryable on the service key."""

    def __init__(
        self,
        transport: EndpointHost,
        local: LocalEndpoint,
        key: str,
        handler: RequestHandler,
        spec: EndpointSpec,
    ) -> None:
        self.transport = transport
        self.local = local
        self.key = key
        self.handler = handler
        self.decode = _codec_of(spec.request, "request").decode
        self.encode = _codec_of(spec.response, "response").encode
        self.pending: dict[_ZenohRequest, None] = {}
        self.closed = False
        self._bad_sources: set[str] = set()
        self.pump: HandlerPump | None = None
        session = transport.session
        self._queryable: Any
        if transport.busy_poll > 0.0:
            # queries wait in a channel that the loop polls (no Python, no GIL on Zenoh's
            # thread): a busy loop then answers without any thread waking it
            self._queryable = session.declare_queryable(
                key, zenoh.handlers.FifoChannel(QUERY_FIFO), complete=True
            )
            self.pump = HandlerPump(
                self._queryable.handler,
                self._on_query_here,
                name=f"aiorobo-srv {key}",
                busy_poll=transport.busy_poll,
            )
        else:
            callback = zenoh.handlers.Callback(self._on_query, indirect=False)
            self._queryable = session.declare_queryable(key, callback, complete=True)

    def _on_query(self, query: zenoh.Query) -> None:
        """On a Zenoh thread: check the attachment, then hand the query to the loop."""
        checked = self._checked(query)
        if checked is not None:
            data, context = checked
            self.transport.caller.call_soon(lambda: self._deliver(query, data, context))

    def _on_query_here(self, query: zenoh.Query) -> None:
        """On the loop (a busy_poll server's pump): check the query and deliver it."""
        checked = self._checked(query)
        if checked is not None:
            self._deliver(query, *checked)

    def _checked(self, query: zenoh.Query) -> tuple[bytes, RequestContext] | None:
        """The request's bytes and context, or None (a malformed query, answered and
        dropped)."""
        attachment = query.attachment
        payload = query.payload
        try:
            seq, stamp, gid = unpack_attachment(
                None if attachment is None else attachment.to_bytes()
            )
        except AttachmentError as exc:
            self._drop_bad(query, str(exc))
            return None
        if payload is None:
            self._drop_bad(query, "the request has no payload")
            return None
        return payload.to_bytes(), RequestContext(gid, seq, stamp)

    def _drop_bad(self, query: zenoh.Query, why: str) -> None:
        source = str(query.key_expr)
        if source not in self._bad_sources:
            self._bad_sources.add(source)
            _log.warning("service %s dropped a malformed request: %s", self.key, why)
        query.reply_err(f"Umalformed request: {why}".encode())
        _drop(query)

    def _deliver(self, query: zenoh.Query, data: bytes, context: RequestContext) -> None:
        if self.closed:
            query.reply_err(f"Uthe server of {self.local.info.name} is closed".encode())
            _drop(query)
            return
        try:
            payload = self.decode(data)
        except Exception as exc:
            query.reply_err(f"Uthe request could not be decoded: {exc}".encode())
            _drop(query)
            return
        request = _ZenohRequest(self, query, payload, context)
        self.pending[request] = None
        self.handler(request)

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        reason = f"the server of {self.local.info.name} went away before answering"
        for request in list(self.pending):
            request.reject(reason)
        if self.pump is not None:
            self.pump.close()
        if self.transport.withdraw(self.local):
            self.transport.undeclare(self._queryable)


class _Call:
    """One pending call: its outcome, and the token that cancels its query. ``done`` is the
    event a callback-fed call waits on (a polled call looks at ``finished`` instead)."""

    __slots__ = ("done", "error", "finished", "result", "token")

    def __init__(self, waited: bool) -> None:
        self.done = anyio.Event() if waited else None
        self.finished = False
        self.result: Any = None
        self.error: BaseException | None = None
        self.token = zenoh.CancellationToken()

    def is_finished(self) -> bool:
        return self.finished

    def finish(self, result: Any = None, error: BaseException | None = None) -> None:
        if not self.finished:
            self.finished = True
            self.result, self.error = result, error
            if self.done is not None:
                self.done.set()


class _ClientEndpoint(LocalEndpoint):
    client: ZenohClient

    def on_unmatched_all(self) -> None:
        self.client.fail_pending(
            ServiceUnavailable(f"the server of {self.info.name} went away before answering")
        )


class ZenohClient(ClientLink):
    """A service client: a querier on the service key (target ALL_COMPLETE, no consolidation)."""

    def __init__(
        self, transport: EndpointHost, local: LocalEndpoint, key: str, spec: EndpointSpec
    ) -> None:
        self.transport = transport
        self.local = local
        if isinstance(local, _ClientEndpoint):
            local.client = self
        self.key = key
        self.name = local.info.name
        self.encode = _codec_of(spec.request, "request").encode
        self.decode = _codec_of(spec.response, "response").decode
        self.pending: dict[int, _Call] = {}
        self.closed = False
        self._busy_poll = transport.busy_poll
        self._waiters: anyio.CapacityLimiter | None = None  # made at the first polled call
        self._soon: Callable[[Callable[[], None]], None] | None = None  # (on the loop) idem
        # None: the session's queries_default_timeout; math.inf (an action's get_result):
        # unbounded, as rmw_zenoh does for result requests
        timeout = spec.reply_timeout
        if timeout is not None and math.isinf(timeout):
            timeout = _UNBOUNDED_S
        self._querier = transport.session.declare_querier(
            key,
            target=zenoh.QueryTarget.ALL_COMPLETE,
            consolidation=zenoh.ConsolidationMode.NONE,
            timeout=timeout,
        )

    endpoint_class = _ClientEndpoint

    def server_count(self) -> int:
        return self.local.matched_count()

    def pending_count(self) -> int:
        return len(self.pending)

    def fail_pending(self, error: BaseException) -> None:
        """Fail every pending call with ``error`` (on the loop)."""
        for call in list(self.pending.values()):
            _cancel(call.token)
            call.finish(error=error)

    def _start(self, sequence_number: int, waited: bool) -> _Call:
        if self.closed:
            raise ClosedError(f"the client of {self.name} is closed")
        if not self.local.matched_count():
            raise ServiceUnavailable(f"no server for service {self.name}")
        call = self.pending[sequence_number] = _Call(waited)
        return call

    async def request_within(self, payload: Any, sequence_number: int, timeout: float) -> Any:
        if self._busy_poll <= 0.0 or timeout != timeout:  # (NaN: refused as the default is)
            return await super().request_within(payload, sequence_number, timeout)
        data = self.encode(payload)
        deadline = time.monotonic() + timeout
        call = self._start(sequence_number, waited=False)
        return await self._polled_request(call, data, sequence_number, deadline)

    async def request(self, payload: Any, sequence_number: int) -> Any:
        data = self.encode(payload)
        if self._busy_poll > 0.0:
            call = self._start(sequence_number, waited=False)
            return await self._polled_request(call, data, sequence_number, math.inf)
        call = self._start(sequence_number, waited=True)
        done = call.done
        assert done is not None
        caller = self.transport.caller

        def on_reply(reply: zenoh.Reply) -> None:
            ok = reply.ok
            if ok is not None:
                data = ok.payload.to_bytes()
                caller.call_soon(lambda: self._on_reply(call, data))
            else:
                err = reply.err
                text = err.payload.to_bytes() if err is not None else b"U"
                caller.call_soon(lambda: self._on_error(call, text))

        def on_done() -> None:
            caller.call_soon(
                lambda: call.finish(error=ServiceUnavailable(f"no server of {self.name} answered"))
            )

        attachment = pack_attachment(sequence_number, time.time_ns(), self.local.info.gid)
        try:
            self._querier.get(
                zenoh.handlers.Callback(on_reply, on_done, indirect=False),
                payload=data,
                attachment=attachment,
                cancellation_token=call.token,
            )
            await done.wait()
        finally:
            self.pending.pop(sequence_number, None)
            if not call.finished:
                _cancel(call.token)
        if call.error is not None:
            raise call.error
        return call.result

    async def _polled_request(
        self, call: _Call, payload: bytes, sequence_number: int, deadline: float
    ) -> Any:
        """busy_poll: the reply comes into a channel that this task polls between the loop's
        other work (for ``busy_poll`` seconds, then it waits for it in a worker thread), until
        ``deadline`` (``time.monotonic()``; past it: ServiceTimeout)."""
        if self._waiters is None:
            self._waiters = anyio.CapacityLimiter(REPLY_WAITERS)
        soon = self._soon
        if soon is None:
            soon = self._soon = loop_scheduler().soon
        attachment = pack_attachment(sequence_number, time.time_ns(), self.local.info.gid)
        answered = False
        try:
            replies = self._querier.get(
                zenoh.handlers.FifoChannel(4),
                payload=payload,
                attachment=attachment,
                cancellation_token=call.token,
            )
            reply = await first_reply(
                replies, self._busy_poll, call.is_finished, self._waiters, deadline
            )
            if reply is None:
                call.finish(error=ServiceUnavailable(f"no server of {self.name} answered"))
            elif reply is TIMED_OUT:
                raise ServiceTimeout(f"no reply from {self.name} in time")
            else:
                answered = True
                ok = reply.ok
                if ok is not None:
                    self._on_reply(call, ok.payload.to_bytes())
                else:
                    err = reply.err
                    self._on_error(call, err.payload.to_bytes() if err is not None else b"U")
        finally:
            self.pending.pop(sequence_number, None)
            if answered:  # what is left of the query (other servers' replies, its end) is
                # cancelled after the caller went on, off the path of the reply
                soon(call.token.cancel)
            else:
                _cancel(call.token)
        if call.error is not None:
            raise call.error
        return call.result

    def _on_reply(self, call: _Call, data: bytes) -> None:
        if call.finished:
            return  # a second server answered too: the first answer wins
        try:
            call.finish(self.decode(data))
        except Exception as exc:
            call.finish(error=ServiceError("DecodeError", str(exc), service=self.name))

    def _on_error(self, call: _Call, text: bytes) -> None:
        message = text.decode("utf-8", "replace")
        if message.startswith("E"):
            error_type, _, detail = message[1:].partition("\n")
            call.finish(error=ServiceError(error_type, detail, service=self.name))
        else:
            call.finish(error=ServiceUnavailable(message[1:] or f"{self.name} refused the call"))

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.fail_pending(ClosedError(f"the client of {self.name} was closed"))
        if self.transport.withdraw(self.local):
            self.transport.undeclare(self._querier)
