"""The in-process transport: sealed message objects delivered by reference (zero-copy).

``MemoryTransport(cdr=True)`` (``Context(transport="memory+cdr")``) serializes every published
message once and delivers the decoded copy, so that codec paths are exercised without a
network. Raw (generic) subscriptions get CDR bytes, serialized once per publish on demand.
"""

from __future__ import annotations

from collections import defaultdict, deque
from typing import Any

from aiorobo._channel import Channel, DirectLink
from aiorobo._errors import WouldBlock
from aiorobo.qos import Durability, check_compatibility
from aiorobo.transport._base import (
    ClientLink,
    EndpointSpec,
    IncompatibleQoS,
    IncompatibleType,
    Matched,
    PublisherLink,
    RemoteLiveliness,
    RequestHandler,
    Sample,
    ServiceLink,
    SubscriptionLink,
    Transport,
)
from aiorobo.transport._graph import NodeInfo

__all__ = ["MemoryTransport"]


def _serialize(msg: Any) -> bytes:
    from aiorobo.codec import serialize

    return serialize(msg)


def _deserialize(data: bytes, msg_type: Any) -> Any:
    from aiorobo.codec import deserialize

    return deserialize(data, msg_type)


class _MemorySubscription(SubscriptionLink):
    def __init__(
        self, transport: MemoryTransport, spec: EndpointSpec, channel: Channel[Sample], raw: bool
    ) -> None:
        self.transport = transport
        self.spec = spec
        self.channel = channel
        self.raw = raw
        self.publishers: list[_MemoryPublisher] = []
        self.incompatible_count = 0

    def matched_count(self) -> int:
        return len(self.publishers)

    def close(self) -> None:
        self.transport._remove_subscription(self)


class _MemoryPublisher(PublisherLink, DirectLink):
    def __init__(self, transport: MemoryTransport, spec: EndpointSpec) -> None:
        self.transport = transport
        self.spec = spec
        qos = spec.info.qos
        self.history: deque[Sample] | None = (
            deque(maxlen=qos.depth) if qos.durability is Durability.TRANSIENT_LOCAL else None
        )
        self.subscriptions: list[_MemorySubscription] = []
        self.incompatible_count = 0
        self._refresh()

    def _refresh(self) -> None:
        """Recompute the delivery lists after a match or unmatch."""
        self.channels = tuple(s.channel for s in self.subscriptions if not s.raw)
        self.raw_channels = tuple(s.channel for s in self.subscriptions if s.raw)
        self.keep_all_channels = tuple(s.channel for s in self.subscriptions if s.channel.keep_all)
        self.blocking = bool(self.keep_all_channels)
        #: True when a sample goes out as it is (no CDR round trip, history or raw peers)
        self.direct = not self.transport.cdr and self.history is None and not self.raw_channels
        # a single direct peer: the publisher fills its channel itself (no call per sample)
        self._set_direct(self.channels[0] if self.direct and len(self.channels) == 1 else None)

    def _prepare(self, sample: Sample) -> Sample:
        if self.transport.cdr:
            msg, stamp, seq, origin = sample
            sample = (_deserialize(_serialize(msg), self.spec.msg_type), stamp, seq, origin)
        if self.history is not None:
            self.history.append(sample)
        return sample

    def _raw_sample(self, sample: Sample) -> Sample:
        msg, stamp, seq, origin = sample
        return (_serialize(msg), stamp, seq, origin)

    def _fan_out(self, sample: Sample) -> None:
        """Put ``sample`` into every direct channel (KEEP_ALL ones must have room)."""
        # Channel.push, inlined per channel (see aiorobo._channel): a call costs more than this
        for channel in self.channels:
            items = channel._items
            if len(items) < channel._limit:
                items.append(sample)
            elif channel._evicting:  # full KEEP_LAST: the append pushes the oldest out
                channel.evicted += 1
                items.append(sample)
            else:
                channel.push(sample)  # a reader to wake, closed (discards), KEEP_ALL full (raises)

    def send_nowait(self, sample: Sample) -> None:
        if self.direct and not self.blocking:
            self._fan_out(sample)
            return
        for channel in self.keep_all_channels:
            if not channel.has_room():
                raise WouldBlock(
                    f"a KEEP_ALL subscription on {self.spec.info.name} is full "
                    f"(depth {channel.depth}); use `await publish()` to wait for room"
                )
        sample = self._prepare(sample)
        for channel in self.channels:
            channel.push(sample)
        if self.raw_channels:
            raw = self._raw_sample(sample)
            for channel in self.raw_channels:
                channel.push(raw)

    def try_send(self, sample: Sample) -> bool:
        for channel in self.keep_all_channels:
            if len(channel._items) >= channel._depth:  # not Channel.has_room(): saves a call
                return False
        if self.direct:
            self._fan_out(sample)
        else:
            self.send_nowait(sample)
        return True

    async def send(self, sample: Sample) -> None:
        sample = self._prepare(sample)
        if self.keep_all_channels:
            for channel in self.channels:
                await channel.put(sample)
        else:
            for channel in self.channels:
                channel.push(sample)
        if self.raw_channels:
            raw = self._raw_sample(sample)
            for channel in self.raw_channels:
                await channel.put(raw)

    def matched_count(self) -> int:
        return len(self.subscriptions)

    def set_alive(self, alive: bool) -> None:
        for sub in self.subscriptions:
            sub.spec.on_event(RemoteLiveliness(self.spec.info, alive))

    def close(self) -> None:
        self.transport._remove_publisher(self)


class MemoryTransport(Transport):
    """Nodes of one process, matched directly; the default transport."""

    name = "memory"

    def __init__(self, *, cdr: bool = False) -> None:
        super().__init__()
        self.cdr = cdr
        self._publishers: defaultdict[str, list[_MemoryPublisher]] = defaultdict(list)
        self._subscriptions: defaultdict[str, list[_MemorySubscription]] = defaultdict(list)

    @property
    def serializes(self) -> bool:  # type: ignore[override]
        return self.cdr

    def add_node(self, node: NodeInfo, key: object) -> None:
        self.graph.add_node(node, key)

    def remove_node(self, node: NodeInfo, key: object) -> None:
        self.graph.remove_node(node, key)

    # -- topics -------------------------------------------------------------------------------

    def create_publisher(self, spec: EndpointSpec) -> PublisherLink:
        publisher = _MemoryPublisher(self, spec)
        self._publishers[spec.info.name].append(publisher)
        self.graph.add_endpoint(spec.info)
        for subscription in tuple(self._subscriptions.get(spec.info.name, ())):
            self._match(publisher, subscription)
        return publisher

    def create_subscription(
        self, spec: EndpointSpec, channel: Channel[Sample], *, raw: bool = False
    ) -> SubscriptionLink:
        subscription = _MemorySubscription(self, spec, channel, raw)
        self._subscriptions[spec.info.name].append(subscription)
        self.graph.add_endpoint(spec.info)
        for publisher in tuple(self._publishers.get(spec.info.name, ())):
            self._match(publisher, subscription)
        return subscription

    def _match(self, pub: _MemoryPublisher, sub: _MemorySubscription) -> None:
        p_info, s_info = pub.spec.info, sub.spec.info
        wanted = s_info.type_name
        if wanted and wanted != p_info.type_name:
            pub.incompatible_count += 1
            sub.incompatible_count += 1
            pub.spec.on_event(IncompatibleType(s_info, pub.incompatible_count))
            sub.spec.on_event(IncompatibleType(p_info, sub.incompatible_count))
            return
        problems = check_compatibility(p_info.qos, s_info.qos)
        if problems:
            pub.incompatible_count += 1
            sub.incompatible_count += 1
            first = problems[0]
            pub.spec.on_event(
                IncompatibleQoS(first.policy, first.reason, s_info, pub.incompatible_count)
            )
            sub.spec.on_event(
                IncompatibleQoS(first.policy, first.reason, p_info, sub.incompatible_count)
            )
            return
        pub.subscriptions.append(sub)
        pub._refresh()
        sub.publishers.append(pub)
        if pub.history and s_info.qos.durability is Durability.TRANSIENT_LOCAL:
            for sample in pub.history:
                sub.channel.push(pub._raw_sample(sample) if sub.raw else sample)
        pub.spec.on_event(Matched(len(pub.subscriptions), 1, s_info))
        sub.spec.on_event(Matched(len(sub.publishers), 1, p_info))

    def _remove_publisher(self, pub: _MemoryPublisher) -> None:
        peers = self._publishers.get(pub.spec.info.name, [])
        if pub not in peers:
            return
        peers.remove(pub)
        self.graph.remove_endpoint(pub.spec.info.gid)
        for sub in pub.subscriptions:
            sub.publishers.remove(pub)
            sub.spec.on_event(Matched(len(sub.publishers), -1, pub.spec.info))
        pub.subscriptions.clear()
        pub._refresh()

    def _remove_subscription(self, sub: _MemorySubscription) -> None:
        peers = self._subscriptions.get(sub.spec.info.name, [])
        if sub not in peers:
            return
        peers.remove(sub)
        self.graph.remove_endpoint(sub.spec.info.gid)
        for pub in sub.publishers:
            pub.subscriptions.remove(sub)
            pub._refresh()
            pub.spec.on_event(Matched(len(pub.subscriptions), -1, sub.spec.info))
        sub.publishers.clear()
        sub.channel.close()

    # -- services -----------------------------------------------------------------------------

    def create_service(self, spec: EndpointSpec, handler: RequestHandler) -> ServiceLink:
        from aiorobo.transport._memory_services import services_of

        return services_of(self).create_service(spec, handler)

    def create_client(self, spec: EndpointSpec) -> ClientLink:
        from aiorobo.transport._memory_services import services_of

        return services_of(self).create_client(spec)
