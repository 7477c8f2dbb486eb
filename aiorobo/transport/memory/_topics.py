"""Publishers and subscriptions in one process: samples handed to sinks by reference.

A publisher keeps the sinks of its matched subscriptions and offers each sample to them
(:class:`aiorobo._channel.FanOut`, the zero-copy path); with a single such sink and nothing to
transform, it hands that sink to the runtime's publisher as its ``direct`` sink, which then
offers to it without any call into the link. ``memory+cdr`` serializes each sample once and
delivers the decoded copy; raw subscriptions get the CDR bytes, serialized once per publish on
demand. TRANSIENT_LOCAL publishers keep their last ``depth`` samples for subscriptions that
match later.
"""

from __future__ import annotations

from collections import deque

from aiorobo._channel import FanOut
from aiorobo._errors import WouldBlock
from aiorobo.events import EndpointInfo, RemoteLiveliness
from aiorobo.qos import Durability
from aiorobo.transport import (
    Codec,
    EndpointSpec,
    LocalEndpoint,
    PublisherLink,
    Sample,
    Sink,
    SubscriptionLink,
)
from aiorobo.transport.memory._registry import Registry

__all__ = ["MemoryPublisher", "MemorySubscription"]


class MemorySubscription(LocalEndpoint, SubscriptionLink):
    """A subscription: its sink, found by the publishers it matches."""

    def __init__(self, registry: Registry, spec: EndpointSpec, sink: Sink) -> None:
        super().__init__(spec.info, spec.on_event)
        self.registry = registry
        self.sink = sink
        self.raw = spec.message is None
        self.keep_all = spec.info.qos.keep_all

    def close(self) -> None:
        self.registry.withdraw(self)


class MemoryPublisher(LocalEndpoint, PublisherLink):
    """A publisher: offers each sample to its matched subscriptions' sinks."""

    def __init__(self, registry: Registry, spec: EndpointSpec) -> None:
        super().__init__(spec.info, spec.on_event)
        self.registry = registry
        codec = spec.message
        assert codec is not None, "a publisher has a type"
        self.codec: Codec = codec
        qos = spec.info.qos
        self.history: deque[Sample] | None = (
            deque(maxlen=qos.depth) if qos.durability is Durability.TRANSIENT_LOCAL else None
        )
        self.subscriptions: list[MemorySubscription] = []
        self._refresh()

    # -- matching -----------------------------------------------------------------------------

    def on_match(self, other: EndpointInfo) -> None:
        sub = self.registry.local(other.gid)
        if not isinstance(sub, MemorySubscription):
            return
        self.subscriptions.append(sub)
        self._refresh()
        if self.history and sub.info.qos.durability is Durability.TRANSIENT_LOCAL:
            for sample in self.history:
                sub.sink.offer(self._raw_sample(sample) if sub.raw else sample)

    def on_unmatch(self, other: EndpointInfo) -> None:
        self.subscriptions = [s for s in self.subscriptions if s.info.gid != other.gid]
        self._refresh()

    def _refresh(self) -> None:
        """Recompute the delivery lists after a match or unmatch."""
        subs = self.subscriptions
        self.sinks = tuple(s.sink for s in subs if not s.raw)
        self.raw_sinks = tuple(s.sink for s in subs if s.raw)
        self.keep_all_sinks = tuple(s.sink for s in subs if s.keep_all)
        self._fan_out = FanOut(self.sinks, self.keep_all_sinks)
        self._fan_out_raw = FanOut(self.raw_sinks)
        self.blocking = bool(self.keep_all_sinks)
        #: True when a sample goes out as it is (no CDR round trip, history or raw peers)
        self.as_is = not self.registry.cdr and self.history is None and not self.raw_sinks
        self.set_direct(self.sinks[0] if self.as_is and len(self.sinks) == 1 else None)

    # -- sending ------------------------------------------------------------------------------

    def _prepare(self, sample: Sample) -> Sample:
        if self.registry.cdr:
            msg, stamp, seq, origin = sample
            codec = self.codec
            sample = (codec.decode(codec.encode(msg)), stamp, seq, origin)
        if self.history is not None:
            self.history.append(sample)
        return sample

    def _raw_sample(self, sample: Sample) -> Sample:
        msg, stamp, seq, origin = sample
        return (self.codec.encode(msg), stamp, seq, origin)

    def _deliver(self, sample: Sample) -> None:
        if self.as_is:
            self._fan_out.offer(sample)
            return
        sample = self._prepare(sample)
        self._fan_out.offer(sample)
        if self.raw_sinks:
            self._fan_out_raw.offer(self._raw_sample(sample))

    def send_nowait(self, sample: Sample) -> None:
        if self.as_is and not self.blocking:
            self._fan_out.offer(sample)
            return
        if self.blocking and self._fan_out.full():
            raise WouldBlock(
                f"a KEEP_ALL subscription on {self.info.name} is full; use `await publish()` "
                "to wait for room"
            )
        self._deliver(sample)

    def try_send(self, sample: Sample) -> bool:
        if self.as_is:  # the room check and the fan-out in one call
            return self._fan_out.offer_if_room(sample)
        if self.blocking and self._fan_out.full():
            return False
        self._deliver(sample)
        return True

    async def send(self, sample: Sample) -> None:
        if not self.blocking:
            self._deliver(sample)
            return
        sample = self._prepare(sample)
        for sink in self.sinks:
            await sink.put(sample)
        if self.raw_sinks:
            raw = self._raw_sample(sample)
            for sink in self.raw_sinks:
                await sink.put(raw)

    def set_alive(self, alive: bool) -> None:
        for sub in self.subscriptions:
            sub.on_event(RemoteLiveliness(self.info, alive))

    def close(self) -> None:
        self.registry.withdraw(self)
