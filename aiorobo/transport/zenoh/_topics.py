"""Publishers and subscriptions over Zenoh, in rmw_zenoh's format.

A publisher serializes each message once and puts the CDR bytes with the 33-byte attachment.
A subscription listens on rmw_zenoh's exact key (type name and hash), so a peer with another
definition never reaches it, and receives into a Zenoh ring channel (KEEP_LAST: it drops its
oldest sample when full) or FIFO channel (KEEP_ALL), with no Python callback and no GIL per
sample; a :class:`HandlerPump` empties it on the loop, a batch at a time, checking each sample
(attachment, CDR), decoding it and offering it to the subscription's sink. TRANSIENT_LOCAL
subscriptions (Zenoh's advanced subscriber, which also fetches the publishers' caches) go
through the same handler and pump. Malformed samples are dropped, counted in the sink's
``dropped`` and logged once per source.
"""

from __future__ import annotations

import logging
import struct
from typing import TYPE_CHECKING, Any

import zenoh
import zenoh.ext

from aiorobo._errors import ClosedError, WouldBlock
from aiorobo.qos import Durability, History, Reliability
from aiorobo.transport import (
    Codec,
    EndpointSpec,
    LocalEndpoint,
    Origin,
    PublisherLink,
    Sample,
    Sink,
    SubscriptionLink,
)
from aiorobo.transport._graph import EndpointKind, GraphEvent
from aiorobo.transport.zenoh._allocator import LARGE_SAMPLE, keep_large_buffers
from aiorobo.transport.zenoh._attachment import (
    AttachmentError,
    unpack_attachment,
)
from aiorobo.transport.zenoh._pump import HandlerPump
from aiorobo.transport.zenoh._sender import PutSender

if TYPE_CHECKING:
    from aiorobo.transport.zenoh._host import EndpointHost

__all__ = ["ZenohPublisher", "ZenohSubscription"]

_log = logging.getLogger("aiorobo.transport.zenoh")
_NS = 1_000_000_000
_ATTACHMENT = struct.Struct("<qqB16s")  # the layout of _attachment, used inline here
#: the least a KEEP_LAST subscription's ring holds: a burst is taken whole into the channel,
#: which counts each sample it pushes out; what the ring itself drops is only seen as a gap
#: in the sequence numbers once a later sample arrives
RING_MIN = 16
#: the most samples a KEEP_ALL subscription leaves in Zenoh's FIFO (beyond its own queue);
#: each pins part of a Zenoh receive buffer (kilobytes, however small the sample) until taken
FIFO_LIMIT = 64


def _gap_baseline(transport: EndpointHost, topic: str) -> tuple[dict[bytes, int], set[bytes]]:
    """Where a KEEP_LAST subscription starts counting each publisher's sequence gaps.

    Every message a publisher sends once the subscription exists is either received or
    dropped. So this session's publishers count from what they had sent before the
    subscription, remote publishers already in the graph from their first sample (what they
    sent before is not this subscription's loss), and publishers that appear later from their
    sequence number 1 (samples lost before the first delivered one are counted too).
    """
    sent = transport.sent_sequences()
    earlier = {
        info.gid
        for info in transport.graph.endpoints(EndpointKind.PUBLISHER, topic)
        if transport.local_endpoint(info.gid) is None
    }
    return sent, earlier


class ZenohPublisher(PublisherLink):
    """One topic publisher: a Zenoh (advanced) publisher plus its liveliness token."""

    def __init__(
        self, transport: EndpointHost, local: LocalEndpoint, key: str, spec: EndpointSpec
    ) -> None:
        self.transport = transport
        self.local = local
        self.key = key
        assert spec.message is not None, "a publisher has a type"
        self._encode = spec.message.encode
        qos = local.info.qos
        reliable = qos.reliability is Reliability.RELIABLE
        block = reliable and qos.history is History.KEEP_ALL
        self.blocking = block
        self.gid = local.info.gid
        options: dict[str, Any] = {
            "congestion_control": (
                zenoh.CongestionControl.BLOCK if block else zenoh.CongestionControl.DROP
            ),
            "reliability": zenoh.Reliability.RELIABLE
            if reliable
            else zenoh.Reliability.BEST_EFFORT,
        }
        session = transport.session
        if qos.durability is Durability.TRANSIENT_LOCAL:
            self._pub: Any = zenoh.ext.declare_advanced_publisher(
                session,
                key,
                cache=zenoh.ext.CacheConfig(max_samples=qos.depth),
                sample_miss_detection=(
                    zenoh.ext.MissDetectionConfig(heartbeat=None, sporadic_heartbeat=0.5)
                    if reliable
                    else None
                ),
                publisher_detection=True,
                **options,
            )
        else:
            self._pub = session.declare_publisher(key, **options)
        self._put = self._pub.put
        #: KEEP_ALL (BLOCK): a thread of its own puts, the loop only queues
        self._sender: PutSender | None = None
        self._pending: tuple[bytes, bytes] | None = None
        if block:
            self._sender = transport.add_sender(
                PutSender(
                    self._put,
                    lambda: transport.undeclare(self._pub),
                    max_count=qos.depth,
                    name=f"aiorobo-pub {key}",
                )
            )

    def send_nowait(self, sample: Sample) -> None:
        msg, stamp, seq, _origin = sample
        payload = self._encode(msg)
        if len(payload) >= LARGE_SAMPLE:
            keep_large_buffers()
        attachment = _ATTACHMENT.pack(seq, stamp, 16, self.gid)
        if self._sender is None:
            self.local.sent_seq = seq
            self._put(payload, attachment=attachment)
        elif self._sender.offer(payload, attachment):
            self.local.sent_seq = seq
        else:
            raise WouldBlock(f"the publisher on {self.local.info.name} has a full queue")

    def try_send(self, sample: Sample) -> bool:
        msg, stamp, seq, _origin = sample
        payload = self._encode(msg)
        if len(payload) >= LARGE_SAMPLE:
            keep_large_buffers()
        attachment = _ATTACHMENT.pack(seq, stamp, 16, self.gid)
        sender = self._sender
        if sender is None:
            self.local.sent_seq = seq
            self._put(payload, attachment=attachment)
            return True
        if sender.offer(payload, attachment):
            self.local.sent_seq = seq
            return True
        self._pending = (payload, attachment)  # serialized once: send() takes it from here
        return False

    async def send(self, sample: Sample) -> None:
        pending, self._pending = self._pending, None
        if pending is None:
            msg, stamp, seq, _origin = sample
            pending = (self._encode(msg), _ATTACHMENT.pack(seq, stamp, 16, self.gid))
            if len(pending[0]) >= LARGE_SAMPLE:
                keep_large_buffers()
        sender = self._sender
        if sender is None:
            self._put(pending[0], attachment=pending[1])
        else:
            while not sender.offer(*pending):
                await sender.wait_for_room()
                if sender.closing:
                    raise ClosedError(f"the publisher on {self.local.info.name} is closed")
        self.local.sent_seq = sample[2]

    def matched_count(self) -> int:
        return self.local.matched_count()

    def close(self) -> None:
        if self.transport.withdraw(self.local):
            if self._sender is None:
                self.transport.undeclare(self._pub)
            else:  # its thread puts what is queued first, then undeclares
                self._sender.close()


class ZenohSubscription(SubscriptionLink):
    """One topic subscription filling a sink from a Zenoh (advanced) subscriber."""

    def __init__(
        self,
        transport: EndpointHost,
        local: LocalEndpoint,
        key: str,
        sink: Sink,
        codec: Codec | None,
    ) -> None:
        self.transport = transport
        self.local = local
        self.gid = local.info.gid  # the wire GID, adopted by the subscription
        self.key = key
        self.sink = sink
        self.raw = codec is None
        self._decode: Any = None if codec is None else codec.decode
        self._origins: dict[bytes, Origin] = {}  # publishers the graph knows -> their Origin
        self._bad_sources: set[str] = set()
        self._graph = transport.graph
        self._provisional: set[bytes] = set()  # publishers the graph does not know yet
        self._stop_listening = self._graph.add_listener(self._on_graph)
        self._refused = local.refused
        qos = local.info.qos
        session = transport.session
        # KEEP_LAST: a ring (at least RING_MIN) drops its oldest sample when full, in Rust,
        # without the GIL; what it drops shows as a gap in the publisher's sequence numbers.
        # While the reader keeps up, the pump moves no more into the sink than it has room
        # for (the rest waits in the ring, where an overflow costs no decoding); a slow
        # reader gets a whole batch, and the sink keeps the newest. KEEP_ALL: a FIFO
        # that the pump fills the sink from only while it has room; when the FIFO (at most
        # FIFO_LIMIT samples) is full too, Zenoh pushes back on the publisher.
        keep_last = qos.history is History.KEEP_LAST
        handler: Any = (
            zenoh.handlers.RingChannel(max(qos.depth, RING_MIN))
            if keep_last
            else zenoh.handlers.FifoChannel(min(qos.depth, FIFO_LIMIT))
        )
        if qos.durability is Durability.TRANSIENT_LOCAL:
            # a late joiner's history starts anywhere in the publisher's sequence: no gaps
            self._count_gaps = False
            reliable = qos.reliability is Reliability.RELIABLE
            self._sub: Any = zenoh.ext.declare_advanced_subscriber(
                session,
                key,
                handler,
                history=zenoh.ext.HistoryConfig(detect_late_publishers=True, max_samples=qos.depth),
                recovery=zenoh.ext.RecoveryConfig(periodic_queries=None, heartbeat=True)
                if reliable
                else None,
                subscriber_detection=True,
            )
        else:
            self._count_gaps = keep_last
            self._sub = session.declare_subscriber(key, handler)
        self._last_seq, self._count_from_first = _gap_baseline(transport, local.info.name)
        self.pump = HandlerPump(
            self._sub.handler,
            self._deliver,
            name=f"aiorobo-sub {key}",
            room=sink.room,
            drop=sink.count_lost,
            wait=transport.keep_all_wait,
            busy_poll=transport.busy_poll,
            keep_last=keep_last,
        )

    # -- on the loop: checking and decoding ----------------------------------------------------

    def _deliver(self, sample: zenoh.Sample) -> int:
        """Check, decode and queue one sample taken from the handler (on the loop); return
        its payload's size.

        The common case (a well-formed attachment from a publisher seen before, CDR that
        decodes) is handled inline; anything else goes through :meth:`_accept`, which says
        what is wrong.
        """
        sink = self.sink
        if sink.closed:
            return 0
        attachment = sample.attachment
        payload = sample.payload.to_bytes()
        size = len(payload)
        if size >= LARGE_SAMPLE:
            keep_large_buffers()
        try:
            seq, stamp, length, gid = _ATTACHMENT.unpack(attachment.to_bytes())  # type: ignore[union-attr]
            origin = self._origins[gid]
            if length != 16 or seq < 0 or stamp < 0 or gid in self._refused:
                raise ValueError
            item: Sample | None = (
                payload if self.raw else self._decode(payload),
                stamp,
                seq,
                origin,
            )
        except Exception:  # let the careful path say what is wrong (or learn the publisher)
            item = self._accept(
                None if attachment is None else attachment.to_bytes(), payload, sample.key_expr
            )
        if item is None:
            return size
        if self._count_gaps:
            self._count_gap(item[3].gid, item[2])
        sink.offer(item)
        return size

    def _count_gap(self, gid: bytes, seq: int) -> None:
        """Count the samples of ``gid`` lost before ``seq`` (in the ring, on the network)."""
        last = self._last_seq.get(gid)
        if last is None:  # a publisher's first sample: count from its sequence number 1,
            # unless it published before this subscription existed
            last = seq - 1 if gid in self._count_from_first else 0
        if seq > last:
            self._last_seq[gid] = seq
            if seq > last + 1:  # the ring (or the network) lost the ones in between
                self.sink.count_lost(seq - last - 1)

    def _bad(self, source: str, why: str) -> None:
        self.sink.count_lost(1)
        if source not in self._bad_sources:
            self._bad_sources.add(source)
            _log.warning(
                "dropped a malformed sample on %s from %s: %s (further ones from it are only "
                "counted)",
                self.local.info.name,
                source,
                why,
            )

    def _accept(
        self, attachment: bytes | None, payload: bytes, key: zenoh.KeyExpr
    ) -> Sample | None:
        """The sink item for a sample, or None (dropped; counted if malformed)."""
        try:
            seq, stamp, length, gid = _ATTACHMENT.unpack(attachment)  # type: ignore[arg-type]
        except (TypeError, struct.error):
            self._reject_attachment(attachment, key)
            return None
        if length != 16 or seq < 0 or stamp < 0:
            self._reject_attachment(attachment, key)
            return None
        if gid in self._refused:
            return None
        if self._count_gaps:  # a bad sample is counted once: as itself, not again as a gap
            self._count_gap(gid, seq)
        origin = self._origins.get(gid) or self._origin(gid)
        if self.raw:
            return (payload, stamp, seq, origin)
        try:
            return (self._decode(payload), stamp, seq, origin)
        except Exception as exc:  # DecodeError, or anything a bad buffer provokes
            self._bad(gid.hex(), f"bad CDR: {exc}")
            return None

    def _reject_attachment(self, attachment: bytes | None, key: zenoh.KeyExpr) -> None:
        try:
            unpack_attachment(attachment)
        except AttachmentError as exc:
            self._bad(str(key), str(exc))
        else:  # pragma: no cover - unpack_attachment refuses whatever the fast path refused
            self._bad(str(key), "malformed attachment")

    def _on_graph(self, event: GraphEvent) -> None:
        endpoint = event.endpoint
        if endpoint is not None and endpoint.gid in self._provisional:
            self._provisional.discard(endpoint.gid)
            self._origins.pop(endpoint.gid, None)  # looked up again at its next sample

    def _origin(self, gid: bytes) -> Origin:
        """The Origin of a publisher first seen (remembered once the graph knows it)."""
        info = self._graph.endpoint(gid)
        if info is None:  # remembered until the graph learns of it (and its lifespan)
            origin = self._origins[gid] = Origin(gid)
            self._provisional.add(gid)
            return origin
        lifespan = info.qos.lifespan
        origin = self._origins[gid] = Origin(gid, round(lifespan * _NS) if lifespan else 0)
        return origin

    # -- on the loop -------------------------------------------------------------------------

    def matched_count(self) -> int:
        return self.local.matched_count()

    def close(self) -> None:
        self._stop_listening()
        self.pump.close()
        if self.transport.withdraw(self.local):
            self.transport.undeclare(self._sub)
