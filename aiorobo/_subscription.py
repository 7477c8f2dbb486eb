"""Subscriptions: the receiving side of a topic.

A :class:`Subscription` is an async iterator over its bounded channel; lifespan, deadline and
liveliness QoS are applied here, on the node's clock. A :class:`GenericSubscription` yields
raw CDR bytes with their type name, for tools and bags.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from aiorobo._channel import Channel, SampleReader
from aiorobo._endpoint import (
    Endpoint,
    EndpointOwner,
    now_function,
    type_name_of,
    wait_until,
    watch_period,
)
from aiorobo._errors import ClosedError, WouldBlock
from aiorobo.events import (
    DeadlineMissed,
    EndpointEvent,
    EndpointInfo,
    EndpointKind,
    LivelinessChanged,
    Matched,
    MessageInfo,
    RemoteLiveliness,
)
from aiorobo.qos import QoS
from aiorobo.transport import EndpointSpec, Sample, SubscriptionLink

__all__ = ["GenericSubscription", "RawMessage", "Subscription", "SubscriptionStatistics"]

M = TypeVar("M")
NS = 1_000_000_000


@dataclass(frozen=True, slots=True)
class SubscriptionStatistics:
    """Counters of one subscription."""

    received: int  #: messages that reached the queue
    dropped: int  #: messages lost to a full KEEP_LAST queue (or counted as lost by a transport)
    expired: int  #: messages discarded because their lifespan had passed
    taken: int  #: messages handed to the application
    queued: int  #: messages waiting in the queue now
    deadline_missed: int  #: deadline periods that passed without a message
    publishers: int  #: matched publishers now
    #: ``"open"``, ``"closed"``, or ``"failed"`` (its handler raised: see ``sub.failure``)
    state: str = "open"


@dataclass(frozen=True, slots=True)
class RawMessage:
    """What a generic subscription yields: CDR bytes and the type name they carry."""

    data: bytes
    type_name: str


class Subscription(Endpoint, Generic[M]):
    """Receives the messages of one topic: an async iterator (``node.create_subscription``).

    Use ``async with`` to close it at the end of a block, ``async for msg in sub``,
    ``await sub.receive()``, ``sub.receive_nowait()`` or ``sub.with_info()``.
    """

    kind = EndpointKind.SUBSCRIPTION

    def __init__(self, owner: EndpointOwner, msg_type: Any, name: str, qos: QoS) -> None:
        type_name = "" if msg_type is None else type_name_of(msg_type)
        super().__init__(owner, msg_type, name, qos, type_name)
        self._now_ns = now_function(owner.clock)
        self._channel: Channel[Sample] = Channel(qos.depth, keep_all=qos.keep_all)
        self._reader = SampleReader(self._channel, self._expired)
        self.expired = 0
        self._alive_gids: set[bytes] = set()
        self._not_alive_gids: set[bytes] = set()
        self._link: SubscriptionLink = owner.transport.create_subscription(
            self._spec(), self._channel
        )
        self._adopt_wire_gid(self._link)
        if qos.deadline is not None:
            owner.spawn_monitor(self._watch_deadline(), f"deadline of subscription {name}")

    # -- receiving ---------------------------------------------------------------------------

    async def _take(self) -> Sample:
        channel = self._channel
        while True:
            try:
                sample = await channel.get()
            except ClosedError:
                raise ClosedError(f"the subscription on {self.topic} is closed") from None
            if sample[3].lifespan_ns and self._expired(sample):
                continue
            return sample

    def _expired(self, sample: Sample) -> bool:
        if self._now_ns() - sample[1] > sample[3].lifespan_ns:
            self.expired += 1
            return True
        return False

    def _take_nowait(self) -> Sample:
        while True:
            try:
                sample = self._channel.get_nowait()
            except WouldBlock:
                raise WouldBlock(f"no message is waiting on {self.topic}") from None
            if sample[3].lifespan_ns and self._expired(sample):
                continue
            return sample

    async def receive(self) -> M:
        """The next message, waiting for one."""
        return (await self._take())[0]  # type: ignore[no-any-return]

    def receive_nowait(self) -> M:
        """The next message if one is waiting; else raises :class:`~aiorobo.WouldBlock`."""
        return self._take_nowait()[0]  # type: ignore[no-any-return]

    def __aiter__(self) -> AsyncIterator[M]:
        # the hot path: the channel's reader takes ready items itself
        return self._reader

    async def __anext__(self) -> M:
        return await self._reader.__anext__()  # type: ignore[no-any-return]

    def with_info(self) -> AsyncIterator[tuple[M, MessageInfo]]:
        """Iterate ``(message, info)`` pairs: source timestamp, publisher GID, sequence number."""
        return self._iterate_with_info()

    async def _iterate_with_info(self) -> AsyncIterator[tuple[M, MessageInfo]]:
        while True:
            try:
                payload, stamp, seq, origin = await self._take()
            except ClosedError:
                return
            yield payload, MessageInfo(stamp, self._now_ns(), origin.gid, seq)

    # -- state -------------------------------------------------------------------------------

    def statistics(self) -> SubscriptionStatistics:
        """Counters: received, dropped, expired, taken, queued, deadline_missed, publishers."""
        channel = self._channel
        return SubscriptionStatistics(
            received=channel.received,
            dropped=channel.dropped,
            expired=self.expired,
            taken=channel.taken - self.expired,
            queued=len(channel),
            deadline_missed=self.deadline_missed,
            publishers=self._link.matched_count(),
            state="failed" if self.failure else "closed" if self._closed else "open",
        )

    @property
    def publisher_count(self) -> int:
        """How many publishers are matched."""
        return self._link.matched_count()

    async def wait_for_publishers(self, count: int = 1, timeout: float | None = None) -> bool:
        """Wait until at least ``count`` publishers are matched; False on timeout."""
        return await wait_until(lambda: self.publisher_count >= count, self, timeout)

    def _matched_changed(self, event: EndpointEvent) -> None:
        """Keep ROS 2's liveliness-changed status: matched publishers are alive or not."""
        alive, not_alive = self._alive_gids, self._not_alive_gids
        before = (len(alive), len(not_alive))
        if isinstance(event, Matched):
            gid = event.remote.gid
            if event.change > 0:
                alive.add(gid)
            else:
                alive.discard(gid)
                not_alive.discard(gid)
        elif isinstance(event, RemoteLiveliness):
            gid = event.remote.gid
            if event.alive and gid in not_alive:
                not_alive.discard(gid)
                alive.add(gid)
            elif not event.alive and gid in alive:
                alive.discard(gid)
                not_alive.add(gid)
        else:
            return
        after = (len(alive), len(not_alive))
        if after != before:
            self._emit(
                LivelinessChanged(after[0], after[1], after[0] - before[0], after[1] - before[1])
            )

    async def _watch_deadline(self) -> None:
        assert self.qos.deadline is not None
        start = self._now_ns()
        await watch_period(
            self,
            round(self.qos.deadline * NS),
            DeadlineMissed,
            lambda: start if self._channel.last is None else self._channel.last[1],
        )

    def close(self) -> None:
        """Stop receiving (also done when leaving ``async with`` or when the node closes)."""
        if not self._closed:
            self._link.close()
            self._channel.close()
            self._close_events()
            self.owner.forget(self)

    async def __aenter__(self) -> Subscription[M]:
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<Subscription {self.topic} [{self.info.type_name}] {self.qos!r}>"


class GenericSubscription(Subscription[RawMessage]):
    """A subscription to any topic that yields :class:`RawMessage` (CDR bytes + type name).

    With no ``type_name`` it accepts every publisher on the topic; the type of each message is
    the publishing endpoint's.
    """

    def __init__(
        self, owner: EndpointOwner, name: str, qos: QoS, type_name: str | None = None
    ) -> None:
        self._wanted_type = type_name or ""
        self._types: dict[bytes, str] = {}  # before super(): matching already reports events
        super().__init__(owner, None, name, qos)

    def _spec(self) -> EndpointSpec:
        info = self.info
        if self._wanted_type:
            info = EndpointInfo(
                info.kind,
                info.name,
                self._wanted_type,
                "",
                info.qos,
                info.node_name,
                info.node_namespace,
                info.gid,
            )
            self.info = info
        return EndpointSpec(info, self._on_event)  # no codec: CDR bytes

    def _on_event(self, event: EndpointEvent) -> None:
        if isinstance(event, Matched) and event.change > 0:
            self._types[event.remote.gid] = event.remote.type_name
        super()._on_event(event)

    def type_of(self, publisher_gid: bytes) -> str:
        """The type name a publisher sends (empty if it is unknown)."""
        return self._types.get(publisher_gid, self._wanted_type)

    async def _take(self) -> Sample:
        payload, stamp, seq, origin = await super()._take()
        return (RawMessage(payload, self.type_of(origin.gid)), stamp, seq, origin)

    def _take_nowait(self) -> Sample:
        payload, stamp, seq, origin = super()._take_nowait()
        return (RawMessage(payload, self.type_of(origin.gid)), stamp, seq, origin)

    def __aiter__(self) -> AsyncIterator[RawMessage]:
        return self

    async def __anext__(self) -> RawMessage:
        try:
            return (await self._take())[0]  # type: ignore[no-any-return]
        except ClosedError:
            raise StopAsyncIteration from None
