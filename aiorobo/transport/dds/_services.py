"""Services on DDS as rmw_cyclonedds_cpp maps them.

A server reads ``rq/<name>Request`` and writes ``rr/<name>Reply``; a client the other way
round. Each request and reply is the encapsulation header, the 16-byte request header
(the client's id: the instance handle of its request writer, and the call's sequence number)
and the CDR body. The client takes only replies that carry its own id. Both halves carry
``serviceid=``/``clientid=`` in USER_DATA; a server answers once the client's reply reader is
matched (waiting a little for discovery, as rmw does).

ROS 2 has no error reply on DDS. Between aiorobo nodes a handler failure or a refused request
travels on the side topic ``aiorobo_service_errors`` (outside ROS's ``rt/``/``rq/``/``rr/``
names, so ROS tools do not show it); a ROS client sees no answer, as with an rclpy server.
Pending calls fail with ServiceUnavailable once no server is matched any more (a server that
closed, or whose participant's lease ran out).
"""

from __future__ import annotations

import hashlib
import itertools
import logging
import time
from typing import TYPE_CHECKING, Any

import anyio
from cyclonedds._clayer import ddspy_take, ddspy_write, ddspy_write_ts
from cyclonedds.core import InstanceState, Listener, Policy, Qos, SampleState, ViewState
from cyclonedds.idl import make_idl_struct
from cyclonedds.idl import types as t
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader

from aiorobo._errors import ClosedError, ServiceError, ServiceUnavailable
from aiorobo.transport import (
    ClientLink,
    Codec,
    EndpointSpec,
    IncomingRequest,
    RequestContext,
    RequestHandler,
    ServiceLink,
)
from aiorobo.transport.dds._entities import MatchState, delete_entity, event_listener
from aiorobo.transport.dds._loop import on_dds_thread
from aiorobo.transport.dds._names import (
    REQUEST_HEADER,
    format_user_data,
    parse_user_data,
    reply_topic,
    request_topic,
)
from aiorobo.transport.dds._qos import to_dds_qos

if TYPE_CHECKING:
    from aiorobo.transport.dds._host import DdsHost

__all__ = ["ERROR_TOPIC", "DdsClient", "DdsServer", "ServiceErrorReply"]

_log = logging.getLogger("aiorobo.transport.dds")
_ANY = SampleState.Any | ViewState.Any | InstanceState.Any
_BATCH = 256
#: the side topic of aiorobo's error replies
ERROR_TOPIC = "aiorobo_service_errors"
#: the error type's hash in USER_DATA (rmw warns about endpoints without one)
ERROR_TYPE_HASH = "RIHS01_" + hashlib.sha256(b"aiorobo::msg::dds_::ServiceError_").hexdigest()
#: how long (s) a server waits for a client's reply reader to be matched before answering
REPLY_MATCH_WAIT = 1.0
_ids = itertools.count(1)


#: an error reply: the call it answers (client id, sequence number), its kind (``E``: the
#: handler raised, ``U``: the server refused the call), the error type and message
ServiceErrorReply: Any = make_idl_struct(
    "ServiceError_",
    "aiorobo::msg::dds_::ServiceError_",
    {
        "client_id": t.uint64,
        "sequence_number": t.int64,
        "kind": str,
        "error_type": str,
        "message": str,
    },
)


def _csid(transport: DdsHost) -> str:
    """A client/service id as rmw writes it: participant prefix, then a counter, dotted hex."""
    raw = transport.participant_gid[:12] + next(_ids).to_bytes(4, "big")
    return ".".join(f"{b:x}" for b in raw)


def _body(data: bytes) -> tuple[int, int, bytes]:
    """``(client id, sequence number, CDR with its encapsulation header)`` of a sample."""
    client_id, seq = REQUEST_HEADER.unpack_from(data, 4)
    return client_id, seq, data[:4] + data[4 + REQUEST_HEADER.size :]


def _sample(client_id: int, seq: int, cdr: bytes) -> bytes:
    return cdr[:4] + REQUEST_HEADER.pack(client_id, seq) + cdr[4:]


class _Pair:
    """The two DDS entities of a server or client, with their own match states."""

    def __init__(
        self, transport: DdsHost, spec: EndpointSpec, *, server: bool, on_data: Any
    ) -> None:
        info = spec.info
        assert spec.request is not None and spec.response is not None, "a service has types"
        self.id_text = _csid(transport)
        key = "serviceid" if server else "clientid"
        names = (request_topic(info.name), reply_topic(info.name))
        types = (spec.request, spec.response)
        read_index = 0 if server else 1
        read_type, write_type = types[read_index], types[1 - read_index]
        read_topic = transport.topic(names[read_index], read_type.definition, header=True)
        write_topic = transport.topic(names[1 - read_index], write_type.definition, header=True)
        self.read_state = MatchState(transport, info, spec.on_event)
        self.write_state = MatchState(transport, info, _ignore)

        def user_data(codec: Codec) -> bytes:
            typehash = transport.type_hash(info, codec)
            return format_user_data(**{key: self.id_text}, typehash=typehash)

        self.reader = DataReader(
            transport.dds_subscriber,
            read_topic,
            to_dds_qos(info.qos, user_data=user_data(read_type), reader=True),
            listener=event_listener(self.read_state, writer=False, on_data=on_data),
        )
        self.writer = DataWriter(
            transport.dds_publisher,
            write_topic,
            to_dds_qos(info.qos, user_data=user_data(write_type)),
            listener=event_listener(self.write_state, writer=True),
        )
        self.read_state.entity = self.reader
        self.write_state.entity = self.writer
        self.reader_gid = bytes(self.reader.guid.bytes)
        self.writer_gid = bytes(self.writer.guid.bytes)

    def delete(self) -> None:
        delete_entity(self.reader)
        delete_entity(self.writer)


def _ignore(_event: Any) -> None:
    pass


class _DdsRequest(IncomingRequest):
    def __init__(
        self, server: DdsServer, payload: Any, context: RequestContext, client_id: int, handle: int
    ) -> None:
        self.server = server
        self.payload = payload
        self.context = context
        self.client_id = client_id
        self.handle = handle
        self.withdrawn = False
        self.on_withdrawn = None
        self.answered = False

    def _finish(self) -> bool:
        if self.answered:
            return False
        self.answered = True
        self.server.pending.pop(self, None)
        return True

    def reply(self, payload: Any) -> None:
        if self._finish():
            cdr = self.server.encode_response(payload)
            data = _sample(self.client_id, self.context.sequence_number, cdr)
            self.server.send_reply(self, data, time.monotonic() + REPLY_MATCH_WAIT)

    def reply_error(self, error_type: str, message: str) -> None:
        if self._finish():
            self.server.transport.errors.send(self, "E", error_type, message)

    def reject(self, reason: str) -> None:
        if self._finish():
            self.server.transport.errors.send(self, "U", "", reason)


class DdsServer(ServiceLink):
    """A service server: reads requests, writes replies."""

    def __init__(self, transport: DdsHost, spec: EndpointSpec, handler: RequestHandler):
        self.transport = transport
        self.handler = handler
        self.name = spec.info.name
        assert spec.request is not None and spec.response is not None, "a service has types"
        self._decode_request = spec.request.decode
        self.encode_response = spec.response.encode
        self.pending: dict[_DdsRequest, None] = {}
        self.closed = False
        self._due = False
        self._bad = False
        self.pair = _Pair(transport, spec, server=True, on_data=self._on_data)
        self.info = transport.register(self, spec, self.pair.reader_gid, writer=False)
        transport.register_half(self.pair.writer_gid, self.info, writer=True)
        self.pair.read_state.info = self.info
        self._on_data(None)

    def _on_data(self, _reader: Any) -> None:  # on Cyclone's thread
        if not self._due and not self.closed:
            self._due = True
            self.transport.caller.call_soon(self._take)

    def _take(self) -> None:
        self._due = False
        if self.closed:
            return
        while True:
            taken = ddspy_take(self.pair.reader._ref, _ANY, _BATCH)
            if not isinstance(taken, list) or not taken:
                return
            for data, info in taken:
                if info.valid_data:
                    self._deliver(data, info)
            if len(taken) < _BATCH:
                return

    def _deliver(self, data: bytes, info: Any) -> None:
        try:
            client_id, seq, cdr = _body(data)
            payload = self._decode_request(cdr)
        except Exception as exc:
            if not self._bad:
                self._bad = True
                _log.warning("service %s dropped a malformed request: %s", self.name, exc)
            return
        handle = int(info.publication_handle)
        gid = self._client_gid(handle, client_id)
        request = _DdsRequest(self, payload, RequestContext(gid, seq, info.source_timestamp),
                              client_id, handle)  # fmt: skip
        self.pending[request] = None
        self.handler(request)

    def _client_gid(self, handle: int, client_id: int) -> bytes:
        try:
            data = self.pair.reader.get_matched_publication_data(handle)
        except Exception:
            data = None
        if data is not None:
            return bytes(data.key.bytes)
        return client_id.to_bytes(8, "little") + (handle & 0xFFFFFFFFFFFFFFFF).to_bytes(8, "little")

    def _client_reader_matched(self, handle: int) -> bool | None:
        """True when the client's reply reader is matched; None when the client is gone."""
        try:
            request_writer = self.pair.reader.get_matched_publication_data(handle)
        except Exception:
            request_writer = None
        if request_writer is None:
            return None
        wanted = parse_user_data(_user_data(request_writer.qos)).get("clientid")
        if wanted is None:
            return True
        writer = self.pair.writer
        for rd in writer.get_matched_subscriptions():
            try:
                data = writer.get_matched_subscription_data(rd)
            except Exception:
                continue
            if data is not None and parse_user_data(_user_data(data.qos)).get("clientid") == wanted:
                return True
        return False

    def send_reply(self, request: _DdsRequest, data: bytes, deadline: float) -> None:
        """Write a reply once the client can receive it (retried on the loop meanwhile)."""
        if self.closed:
            return
        present = self._client_reader_matched(request.handle)
        if present is None:
            return  # the client went away
        if not present and time.monotonic() < deadline:
            self.transport.caller.call_later(0.01, lambda: self.send_reply(request, data, deadline))
            return
        ddspy_write_ts(self.pair.writer._ref, data, time.time_ns())

    def close(self) -> None:
        if self.closed:
            return
        reason = f"the server of {self.name} went away before answering"
        for request in list(self.pending):
            request.reject(reason)
        self.closed = True
        if self.transport.withdraw(self.pair.reader_gid):
            self.transport.withdraw(self.pair.writer_gid)
            self.pair.delete()


class _Call:
    __slots__ = ("done", "error", "result")

    def __init__(self) -> None:
        self.done = anyio.Event()
        self.result: Any = None
        self.error: BaseException | None = None

    def finish(self, result: Any = None, error: BaseException | None = None) -> None:
        if not self.done.is_set():
            self.result, self.error = result, error
            self.done.set()


class DdsClient(ClientLink):
    """A service client: writes requests, takes the replies addressed to it."""

    def __init__(self, transport: DdsHost, spec: EndpointSpec) -> None:
        self.transport = transport
        self.name = spec.info.name
        assert spec.request is not None and spec.response is not None, "a service has types"
        self._encode_request = spec.request.encode
        self._decode_response = spec.response.decode
        self.pending: dict[int, _Call] = {}
        self.closed = False
        self._due = False
        self.pair = _Pair(transport, spec, server=False, on_data=self._on_data)
        self.pair.write_state.on_event = spec.on_event
        self.pair.write_state.on_unmatched_all = self._servers_gone
        self.pair.read_state.on_event = _ignore
        self.client_id = int(self.pair.writer.instance_handle) & 0xFFFFFFFFFFFFFFFF
        self.info = transport.register(self, spec, self.pair.writer_gid, writer=True)
        transport.register_half(self.pair.reader_gid, self.info, writer=False)
        self.pair.write_state.info = self.info
        transport.errors.add_client(self)

    def _on_data(self, _reader: Any) -> None:  # on Cyclone's thread
        if not self._due and not self.closed:
            self._due = True
            self.transport.caller.call_soon(self._take)

    def _take(self) -> None:
        self._due = False
        while not self.closed:
            taken = ddspy_take(self.pair.reader._ref, _ANY, _BATCH)
            if not isinstance(taken, list) or not taken:
                return
            for data, info in taken:
                if info.valid_data:
                    self._on_reply(data)
            if len(taken) < _BATCH:
                return

    def _on_reply(self, data: bytes) -> None:
        try:
            client_id, seq, cdr = _body(data)
        except Exception:
            return
        if client_id != self.client_id:
            return  # another client's reply
        call = self.pending.get(seq)
        if call is None:
            return
        try:
            call.finish(self._decode_response(cdr))
        except Exception as exc:
            call.finish(error=ServiceError("DecodeError", str(exc), service=self.name))

    def on_error(self, reply: Any) -> None:
        """An error reply for one of this client's calls."""
        call = self.pending.get(reply.sequence_number)
        if call is None:
            return
        if reply.kind == "E":
            call.finish(error=ServiceError(reply.error_type, reply.message, service=self.name))
        else:
            call.finish(error=ServiceUnavailable(reply.message or f"{self.name} refused the call"))

    def _servers_gone(self) -> None:
        error = ServiceUnavailable(f"the server of {self.name} went away before answering")
        for call in list(self.pending.values()):
            call.finish(error=error)

    def server_count(self) -> int:
        return min(self.pair.write_state.count, self.pair.read_state.count)

    def pending_count(self) -> int:
        return len(self.pending)

    async def request(self, payload: Any, sequence_number: int) -> Any:
        if self.closed:
            raise ClosedError(f"the client of {self.name} is closed")
        if not self.server_count():
            raise ServiceUnavailable(f"no server for service {self.name}")
        call = _Call()
        self.pending[sequence_number] = call
        try:
            data = _sample(self.client_id, sequence_number, self._encode_request(payload))
            ret = ddspy_write_ts(self.pair.writer._ref, data, time.time_ns())
            if ret < 0:
                raise ServiceUnavailable(f"the request to {self.name} could not be sent ({ret})")
            await call.done.wait()
        finally:
            self.pending.pop(sequence_number, None)
        if call.error is not None:
            raise call.error
        return call.result

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        error = ClosedError(f"the client of {self.name} was closed")
        for call in list(self.pending.values()):
            call.finish(error=error)
        self.transport.errors.remove_client(self)
        if self.transport.withdraw(self.pair.writer_gid):
            self.transport.withdraw(self.pair.reader_gid)
            self.pair.delete()


class ErrorChannel:
    """The side topic of error replies: one writer and one reader per participant."""

    def __init__(self, transport: DdsHost) -> None:
        from cyclonedds.topic import Topic

        self.transport = transport
        self._clients: dict[int, DdsClient] = {}
        self._due = False
        topic = Topic(transport.participant, ERROR_TOPIC, ServiceErrorReply)
        qos = Qos(
            Policy.Reliability.Reliable(max_blocking_time=100_000_000),
            Policy.History.KeepLast(64),
            Policy.Userdata(format_user_data(typehash=ERROR_TYPE_HASH)),
        )
        self.writer = DataWriter(transport.dds_publisher, topic, qos)
        self.reader = DataReader(
            transport.dds_subscriber,
            topic,
            qos,
            listener=Listener(on_data_available=on_dds_thread(self._on_data)),  # type: ignore[no-untyped-call]
        )

    def add_client(self, client: DdsClient) -> None:
        self._clients[client.client_id] = client

    def remove_client(self, client: DdsClient) -> None:
        self._clients.pop(client.client_id, None)

    def send(self, request: _DdsRequest, kind: str, error_type: str, message: str) -> None:
        reply = ServiceErrorReply(
            client_id=request.client_id,
            sequence_number=request.context.sequence_number,
            kind=kind,
            error_type=error_type,
            message=message,
        )
        ddspy_write(self.writer._ref, reply.serialize())

    def _on_data(self, _reader: Any) -> None:
        if not self._due:
            self._due = True
            self.transport.caller.call_soon(self._take)

    def _take(self) -> None:
        self._due = False
        for reply in self.reader.take(_BATCH):
            client = self._clients.get(reply.client_id)
            if client is not None:
                client.on_error(reply)


def _user_data(qos: Any) -> bytes:
    try:
        return bytes(qos[Policy.Userdata].data or b"")
    except Exception:
        return b""
