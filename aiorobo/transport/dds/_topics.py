"""Publishers and subscriptions on DDS topics ``rt/<name>``, carrying aiorobo's CDR bytes.

A publisher serializes each message once and writes the bytes (with the message's source
timestamp) through the binding's raw write. A subscription's listener runs on Cyclone's thread:
KEEP_LAST takes the samples at once into a bounded inbox (the oldest dropped and counted when
it overflows), so that nothing is lost uncounted inside DDS; KEEP_ALL leaves them in the DDS
reader, bounded by its depth, so that a full subscription holds reliable writers back, and the
loop takes only what its queue has room for. Either way one loop wake-up per batch decodes
and queues the samples; with ``busy_poll`` the loop keeps looking for the next sample itself
for a while after one arrived, and the listener wakes nobody meanwhile. DDS does not pass a
writer's sequence numbers through the binding: a sample's sequence number is its rank among
those received from its publisher.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from typing import TYPE_CHECKING, Any

import anyio
from cyclonedds._clayer import ddspy_take, ddspy_write_ts
from cyclonedds.core import InstanceState, SampleState, ViewState
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader

from aiorobo._errors import TransportError, WouldBlock
from aiorobo.qos import History, Reliability
from aiorobo.transport import (
    Codec,
    EndpointSpec,
    Origin,
    PublisherLink,
    Sample,
    Sink,
    SubscriptionLink,
)
from aiorobo.transport._cores import yield_core
from aiorobo.transport.dds._entities import MatchState, delete_entity, event_listener
from aiorobo.transport.dds._names import format_user_data, topic_name
from aiorobo.transport.dds._qos import to_dds_qos

if TYPE_CHECKING:
    from aiorobo.transport.dds._host import DdsHost

__all__ = ["DdsPublisher", "DdsSubscription"]

_log = logging.getLogger("aiorobo.transport.dds")
_ANY = SampleState.Any | ViewState.Any | InstanceState.Any
_NS = 1_000_000_000
_TIMEOUT = -10  # DDS_RETCODE_TIMEOUT
#: what a raw publisher writes as it is (CDR bytes); a tuple, cheaper to test than a union
_RAW = (bytes, bytearray, memoryview)
#: the most samples one take moves
BATCH = 256
#: how often (s) a full KEEP_ALL subscription looks for room again (a blocked KEEP_ALL
#: publisher starts there and doubles up to RETRY_MAX)
RETRY = 0.001
RETRY_MAX = 0.02


class DdsPublisher(PublisherLink):
    """One topic publisher: a DDS writer on ``rt/<name>``."""

    def __init__(self, transport: DdsHost, spec: EndpointSpec, codec: Codec) -> None:
        self.transport = transport
        self._encode = codec.encode
        info = spec.info
        qos = info.qos
        self.blocking = qos.history is History.KEEP_ALL and qos.reliability is Reliability.RELIABLE
        topic = transport.topic(topic_name(info.name), codec.definition)
        self.state = MatchState(transport, info, spec.on_event)
        user_data = format_user_data(typehash=transport.type_hash(info, codec))
        self.writer = DataWriter(
            transport.dds_publisher,
            topic,
            to_dds_qos(qos, user_data=user_data),
            listener=event_listener(self.state, writer=True),
        )
        self.gid = bytes(self.writer.guid.bytes)
        self.state.entity = self.writer
        self._ref = self.writer._ref
        self.info = transport.register(self, spec, self.gid, writer=True)
        self.state.info = self.info

    def send_nowait(self, sample: Sample) -> None:
        msg, stamp, _seq, _origin = sample
        data = msg if isinstance(msg, _RAW) else self._encode(msg)
        ret = ddspy_write_ts(self._ref, data, stamp)
        if ret < 0:
            if ret == _TIMEOUT:
                raise WouldBlock("a KEEP_ALL subscription of this publisher is full")
            raise TransportError(f"DDS refused the sample on {self.info.name} (error {ret})")

    def try_send(self, sample: Sample) -> bool:
        msg, stamp, _seq, _origin = sample
        data = msg if isinstance(msg, _RAW) else self._encode(msg)
        ret = ddspy_write_ts(self._ref, data, stamp)
        if ret >= 0:
            return True
        if ret == _TIMEOUT:
            return False
        raise TransportError(f"DDS refused the sample on {self.info.name} (error {ret})")

    async def send(self, sample: Sample) -> None:
        msg, stamp, _seq, _origin = sample
        data = msg if isinstance(msg, _RAW) else self._encode(msg)
        ref, delay = self._ref, RETRY
        while True:
            ret = ddspy_write_ts(ref, data, stamp)  # a KEEP_ALL writer returns at once if full
            if ret >= 0:
                return
            if ret != _TIMEOUT:
                raise TransportError(f"DDS refused the sample on {self.info.name} (error {ret})")
            await anyio.sleep(delay)  # a full KEEP_ALL reader: wait for its acknowledgements
            delay = min(delay * 2, RETRY_MAX)

    def matched_count(self) -> int:
        return self.state.count

    def close(self) -> None:
        if self.transport.withdraw(self.gid):
            self.state.closed = True
            delete_entity(self.writer)


class DdsSubscription(SubscriptionLink):
    """One topic subscription: a DDS reader on ``rt/<name>`` filling a sink."""

    def __init__(
        self,
        transport: DdsHost,
        spec: EndpointSpec,
        codec: Codec,
        sink: Sink,
        *,
        raw: bool,
    ) -> None:
        self.transport = transport
        self.sink = sink
        self._decode = codec.decode
        self.raw = raw
        info = spec.info
        self.depth = info.qos.depth
        self.keep_all = info.qos.history is History.KEEP_ALL
        self._inbox: deque[tuple[bytes, Any]] = deque()
        self._lock = threading.Lock()
        self._lost = 0
        self._due = False
        self._busy_poll = transport.busy_poll
        self._polling = False
        self._poll_until = 0.0
        self._retry_due = False
        self._closed = False
        self._origins: dict[int, Origin] = {}
        self._counts: dict[int, int] = {}
        self._bad: set[int] = set()
        self._ref: Any = None
        self.state = MatchState(transport, info, spec.on_event)
        topic = transport.topic(topic_name(info.name), codec.definition)
        user_data = format_user_data(typehash=transport.type_hash(info, codec))
        self.reader = DataReader(
            transport.dds_subscriber,
            topic,
            to_dds_qos(info.qos, user_data=user_data, reader=True),
            listener=event_listener(self.state, writer=False, on_data=self._on_data),
        )
        self._ref = self.reader._ref
        self.state.entity = self.reader
        self.gid = bytes(self.reader.guid.bytes)
        self.info = transport.register(self, spec, self.gid, writer=False)
        self.state.info = self.info
        self._on_data(None)  # samples that arrived while the reader was being created

    # -- on Cyclone's thread ---------------------------------------------------------------

    def _on_data(self, _reader: Any) -> None:
        if self._closed or self._ref is None:
            return  # closed, or still being created (taken once it is)
        if not self.keep_all:
            taken = ddspy_take(self._ref, _ANY, BATCH)
            if isinstance(taken, list) and taken:
                with self._lock:
                    inbox = self._inbox
                    inbox.extend(taken)
                    excess = len(inbox) - self.depth
                    for _ in range(max(0, excess)):
                        inbox.popleft()
                    self._lost += max(0, excess)
        if not self._due:
            self._due = True
            self.transport.caller.call_soon(self._drain)

    # -- on the loop --------------------------------------------------------------------------

    def _drain(self) -> None:
        self._due = False
        if self._closed or self.sink.closed:
            return
        delivered = self._drain_keep_all() if self.keep_all else self._drain_inbox(False)
        if delivered and self._busy_poll > 0.0 and not self._polling:
            # busy polling: the loop looks again between its other callbacks, and the
            # listener wakes nobody meanwhile (the loop is awake)
            self._due = self._polling = True
            self._poll_until = time.monotonic() + self._busy_poll
            self.transport.caller.call_next(self._poll)

    @property
    def busy_polling(self) -> bool:
        """True while the loop polls the reader itself (``busy_poll``), not the listener."""
        return self._polling

    def _poll(self) -> None:
        """Busy polling: look again after the other ready callbacks, until ``busy_poll``
        seconds passed without a sample; then wait for the listener's wake-up again."""
        if self._closed or self.sink.closed:
            self._polling = False
            return
        if self._deliver():
            self._poll_until = time.monotonic() + self._busy_poll
        elif time.monotonic() >= self._poll_until:
            self._polling = self._due = False
            if self._deliver():  # came while the listener woke nobody
                self._due = self._polling = True
                self._poll_until = time.monotonic() + self._busy_poll
            else:
                return
        yield_core()
        self.transport.caller.call_next(self._poll)

    def _deliver(self) -> int:
        """Busy polling: offer what arrived to the sink, taken from the DDS reader (not waiting
        for the listener); how many samples that was."""
        if self._closed or self.sink.closed:
            return 0
        return self._drain_keep_all() if self.keep_all else self._drain_inbox(True)

    def _drain_inbox(self, from_reader: bool) -> int:
        """KEEP_LAST: offer the inbox (and, ``from_reader``, what the DDS reader holds) to the
        sink, the newest ``depth`` of it; how many samples that was."""
        with self._lock:
            if from_reader:
                taken = ddspy_take(self._ref, _ANY, BATCH)
                if isinstance(taken, list) and taken:
                    self._inbox.extend(taken)
            items = list(self._inbox)
            self._inbox.clear()
            lost, self._lost = self._lost, 0
        excess = len(items) - self.depth
        if excess > 0:  # KEEP_LAST keeps the newest
            del items[:excess]
            lost += excess
        if lost:
            self.sink.count_lost(lost)
        offer = self.sink.offer
        for data, sample_info in items:
            item = self._item(data, sample_info)
            if item is not None:
                offer(item)
        return len(items)

    def _drain_keep_all(self) -> int:
        sink = self.sink
        delivered = 0
        while True:
            room = sink.room()
            if room <= 0:
                if not self._retry_due:
                    self._retry_due = True
                    self.transport.caller.call_later(RETRY, self._retry)
                return delivered
            wanted = min(room, BATCH)
            taken = ddspy_take(self._ref, _ANY, wanted)
            if not isinstance(taken, list) or not taken:
                return delivered
            delivered += len(taken)
            for data, sample_info in taken:
                item = self._item(data, sample_info)
                if item is not None:
                    sink.offer(item)
            if len(taken) < wanted:
                return delivered  # the reader is empty: what arrives next calls the listener

    def _retry(self) -> None:
        self._retry_due = False
        if not self._closed:
            self._drain_keep_all()

    def _origin(self, handle: int) -> Origin:
        origin = self._origins.get(handle)
        if origin is None:
            lifespan = 0
            try:
                data = self.reader.get_matched_publication_data(handle)
            except Exception:
                data = None
            if data is not None:
                gid = bytes(data.key.bytes)
                known = self.transport.graph.endpoint(gid)
                if known is not None and known.qos.lifespan:
                    lifespan = round(known.qos.lifespan * _NS)
            else:
                gid = (handle & 0xFFFFFFFFFFFFFFFF).to_bytes(8, "little") + b"\0" * 8
            origin = self._origins[handle] = Origin(gid, lifespan)
        return origin

    def _item(self, data: bytes, sample_info: Any) -> Sample | None:
        if not sample_info.valid_data:
            return None
        handle = sample_info.publication_handle
        seq = self._counts.get(handle, 0) + 1
        self._counts[handle] = seq
        origin = self._origins.get(handle) or self._origin(handle)
        if self.raw:
            return (data, sample_info.source_timestamp, seq, origin)
        try:
            msg = self._decode(data)
        except Exception as exc:
            self.sink.count_lost(1)
            if handle not in self._bad:
                self._bad.add(handle)
                _log.warning(
                    "dropped a malformed sample on %s from %s: %s (further ones are only counted)",
                    self.info.name,
                    origin.gid.hex(),
                    exc,
                )
            return None
        return (msg, sample_info.source_timestamp, seq, origin)

    def matched_count(self) -> int:
        return self.state.count

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.transport.withdraw(self.gid):
            self.state.closed = True
            delete_entity(self.reader)
