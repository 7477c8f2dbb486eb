"""Publishers and subscriptions over Zenoh, in rmw_zenoh's format.

A publisher serializes each message once and puts the CDR bytes with the 33-byte attachment.
A subscription's Zenoh callback only copies each sample's bytes into a :class:`SampleInbox`;
the loop then checks a whole batch (attachment, type hash in the key, CDR) and decodes it, so a
Zenoh thread holds the GIL only briefly per sample. Malformed samples are dropped, counted in
the channel's ``dropped`` and logged once per source.
"""

from __future__ import annotations

import logging
import struct
from typing import TYPE_CHECKING, Any

import anyio

import zenoh
import zenoh.ext
from aiorobo._channel import Channel
from aiorobo.qos import Durability, History, Reliability
from aiorobo.transport._base import Origin, PublisherLink, Sample, SubscriptionLink
from aiorobo.transport.zenoh._attachment import (
    AttachmentError,
    pack_attachment,
    unpack_attachment,
)
from aiorobo.transport.zenoh._bridge import SampleInbox
from aiorobo.transport.zenoh._matching import LocalEndpoint

if TYPE_CHECKING:
    from aiorobo.transport.zenoh._transport import ZenohTransport

__all__ = ["ZenohPublisher", "ZenohSubscription"]

_log = logging.getLogger("aiorobo.transport.zenoh")
_NS = 1_000_000_000
_ATTACHMENT = struct.Struct("<qqB16s")  # the layout of _attachment, unpacked inline here


def _serialize(msg: Any) -> bytes:
    from aiorobo.codec import serialize

    return serialize(msg)


def _miss_detection() -> zenoh.ext.MissDetectionConfig:
    """rmw_zenoh's reliable TRANSIENT_LOCAL publishers: a sporadic 500 ms heartbeat."""
    return zenoh.ext.MissDetectionConfig(heartbeat=None, sporadic_heartbeat=0.5)


def _recovery() -> zenoh.ext.RecoveryConfig:
    """rmw_zenoh's reliable TRANSIENT_LOCAL subscriptions: recovery from heartbeats."""
    return zenoh.ext.RecoveryConfig(periodic_queries=None, heartbeat=True)


class ZenohPublisher(PublisherLink):
    """One topic publisher: a Zenoh (advanced) publisher plus its liveliness token."""

    def __init__(self, transport: ZenohTransport, local: LocalEndpoint, key: str) -> None:
        self.transport = transport
        self.local = local
        self.key = key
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

    def _payload(self, sample: Sample) -> tuple[bytes, bytes]:
        msg, stamp, seq, _origin = sample
        return _serialize(msg), pack_attachment(seq, stamp, self.gid)

    def send_nowait(self, sample: Sample) -> None:
        msg, stamp, seq, _origin = sample
        self._put(_serialize(msg), attachment=pack_attachment(seq, stamp, self.gid))

    def try_send(self, sample: Sample) -> bool:
        if self.blocking:
            return False  # a BLOCK put may wait for the network: done in a worker thread
        self.send_nowait(sample)
        return True

    async def send(self, sample: Sample) -> None:
        payload, attachment = self._payload(sample)
        if not self.blocking:
            self._put(payload, attachment=attachment)
            return
        await anyio.to_thread.run_sync(lambda: self._put(payload, attachment=attachment))

    def matched_count(self) -> int:
        return self.local.matched_count()

    def close(self) -> None:
        if self.transport.withdraw(self.local):
            self.transport.undeclare(self._pub)


class ZenohSubscription(SubscriptionLink):
    """One topic subscription filling a channel from a Zenoh (advanced) subscriber."""

    def __init__(
        self,
        transport: ZenohTransport,
        local: LocalEndpoint,
        key: str,
        channel: Channel[Sample],
        msg_type: Any,
        *,
        subscribe_key: str,
        raw: bool,
    ) -> None:
        self.transport = transport
        self.local = local
        self.gid = local.info.gid  # the wire GID, adopted by the subscription
        self.key = key
        self.channel = channel
        self.msg_type = msg_type
        self.raw = raw
        self.inbox = SampleInbox(channel, wait=transport.keep_all_wait, accept=self._accept)
        self._check_key = subscribe_key != key and not raw
        self._key_expr = zenoh.KeyExpr(key)
        self._origins: dict[bytes, Origin] = {}  # publishers the graph knows -> their Origin
        self._bad_sources: set[str] = set()
        self._graph = transport.graph
        self._refused = local.refused
        if not raw:
            from aiorobo.codec import deserialize

            self._decode = deserialize
        qos = local.info.qos
        callback = zenoh.handlers.Callback(self._on_sample, indirect=False)
        session = transport.session
        if qos.durability is Durability.TRANSIENT_LOCAL:
            reliable = qos.reliability is Reliability.RELIABLE
            self._sub: Any = zenoh.ext.declare_advanced_subscriber(
                session,
                subscribe_key,
                callback,
                history=zenoh.ext.HistoryConfig(detect_late_publishers=True, max_samples=qos.depth),
                recovery=zenoh.ext.RecoveryConfig(periodic_queries=None, heartbeat=True)
                if reliable
                else None,
                subscriber_detection=True,
            )
        else:
            self._sub = session.declare_subscriber(subscribe_key, callback)

    # -- on a Zenoh thread -------------------------------------------------------------------

    def _on_sample(self, sample: zenoh.Sample) -> None:
        """Copy the sample's bytes out (a held Sample pins Zenoh's receive buffer) and queue
        them; everything else happens on the loop, a batch at a time."""
        attachment = sample.attachment
        self.inbox.offer(
            (
                None if attachment is None else attachment.to_bytes(),
                sample.payload.to_bytes(),
                sample.key_expr,
            )
        )

    # -- on the loop: checking and decoding ----------------------------------------------------

    def _bad(self, source: str, why: str) -> None:
        self.channel.count_drop(1)
        if source not in self._bad_sources:
            self._bad_sources.add(source)
            _log.warning(
                "dropped a malformed sample on %s from %s: %s (further ones from it are only "
                "counted)",
                self.local.info.name,
                source,
                why,
            )

    def _accept(self, received: tuple[bytes | None, bytes, zenoh.KeyExpr]) -> Sample | None:
        """The channel item for ``(attachment, payload, key)``, or None (dropped; counted if
        malformed)."""
        attachment, payload, key = received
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
        if self._check_key and key != self._key_expr:
            self._bad(gid.hex(), f"another type or type hash ({key})")
            return None
        origin = self._origins.get(gid) or self._origin(gid)
        if self.raw:
            return (payload, stamp, seq, origin)
        try:
            return (self._decode(payload, self.msg_type), stamp, seq, origin)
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

    def _origin(self, gid: bytes) -> Origin:
        """The Origin of a publisher first seen (remembered once the graph knows it)."""
        info = self._graph.endpoint(gid)
        if info is None:
            return Origin(gid)  # not remembered: the graph may learn its lifespan later
        lifespan = info.qos.lifespan
        origin = self._origins[gid] = Origin(gid, round(lifespan * _NS) if lifespan else 0)
        return origin

    # -- on the loop -------------------------------------------------------------------------

    def matched_count(self) -> int:
        return self.local.matched_count()

    def close(self) -> None:
        if self.transport.withdraw(self.local):
            self.transport.undeclare(self._sub)
        self.channel.close()
