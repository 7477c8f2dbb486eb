"""Publishers and subscriptions over Zenoh, in rmw_zenoh's format.

A publisher serializes each message once and puts the CDR bytes with the 33-byte attachment.
A subscription checks each sample (attachment, type hash in the key, CDR) on the Zenoh thread
that delivers it, then hands it to the loop through a :class:`SampleInbox`. Malformed samples
are dropped, counted in the channel's ``dropped`` and logged once per source.
"""

from __future__ import annotations

import logging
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
        self.inbox = SampleInbox(channel, wait=transport.keep_all_wait)
        self._check_key = subscribe_key != key and not raw
        self._origins: dict[bytes, Origin] = {}
        self._bad_sources: set[str] = set()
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

    def _bad(self, source: str, why: str) -> None:
        self.inbox.count_lost()
        if source not in self._bad_sources:
            self._bad_sources.add(source)
            _log.warning(
                "dropped a malformed sample on %s from %s: %s (further ones from it are only "
                "counted)",
                self.local.info.name,
                source,
                why,
            )

    def _origin(self, gid: bytes) -> Origin:
        origin = self._origins.get(gid)
        if origin is None:
            info = self.transport.graph.endpoint(gid)
            if info is None:
                return Origin(gid)
            lifespan = info.qos.lifespan
            origin = self._origins[gid] = Origin(gid, round(lifespan * _NS) if lifespan else 0)
        return origin

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            attachment = sample.attachment
            seq, stamp, gid = unpack_attachment(
                None if attachment is None else attachment.to_bytes()
            )
        except AttachmentError as exc:
            self._bad(str(sample.key_expr), str(exc))
            return
        if gid in self.local.refused:
            return
        if self._check_key and str(sample.key_expr) != self.key:
            self._bad(gid.hex(), f"another type or type hash ({sample.key_expr})")
            return
        payload = sample.payload.to_bytes()
        if self.raw:
            value: Any = payload
        else:
            try:
                value = self._decode(payload, self.msg_type)
            except Exception as exc:  # DecodeError, or anything a bad buffer provokes
                self._bad(gid.hex(), f"bad CDR: {exc}")
                return
        self.inbox.offer((value, stamp, seq, self._origin(gid)))

    # -- on the loop -------------------------------------------------------------------------

    def matched_count(self) -> int:
        return self.local.matched_count()

    def close(self) -> None:
        if self.transport.withdraw(self.local):
            self.transport.undeclare(self._sub)
        self.channel.close()
