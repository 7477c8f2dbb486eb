"""Publishers and subscriptions: the user-facing side of a topic.

A :class:`Publisher` seals each message and hands one shared sample to the transport (zero
copy in process). A :class:`Subscription` is an async iterator over its bounded channel;
lifespan, deadline and liveliness QoS are applied here, on the node's clock.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic, TypeVar

import anyio
import anyio.lowlevel

from aiorobo._channel import CHECKPOINT_EVERY, Channel, DirectLink
from aiorobo._errors import ClosedError, WouldBlock
from aiorobo._message import _SealedPrivate
from aiorobo.clock import Clock, SystemClock
from aiorobo.qos import Liveliness, QoS
from aiorobo.transport._base import (
    DeadlineMissed,
    EndpointEvent,
    EndpointSpec,
    IncompatibleQoS,
    IncompatibleType,
    LivelinessChanged,
    LivelinessLost,
    Matched,
    MessageInfo,
    Origin,
    PublisherLink,
    RemoteLiveliness,
    Sample,
    SubscriptionLink,
    new_gid,
)
from aiorobo.transport._graph import EndpointInfo, EndpointKind

if TYPE_CHECKING:
    from aiorobo._node import Node

__all__ = [
    "GenericSubscription",
    "Publisher",
    "RawMessage",
    "Subscription",
    "SubscriptionStatistics",
]

M = TypeVar("M")
NS = 1_000_000_000
_EVENT_QUEUE_DEPTH = 100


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


@dataclass(frozen=True, slots=True)
class RawMessage:
    """What a generic subscription yields: CDR bytes and the type name they carry."""

    data: bytes
    type_name: str


class _Endpoint:
    """What publishers and subscriptions share: graph identity, events and their monitors."""

    kind: EndpointKind

    def __init__(self, node: Node, msg_type: Any, name: str, qos: QoS, type_name: str) -> None:
        self.node = node
        self.msg_type = msg_type
        self.qos = qos
        self.gid = new_gid()
        self.info = EndpointInfo(
            kind=self.kind,
            name=name,
            type_name=type_name,
            type_hash=getattr(msg_type, "__ros_hash__", "") if msg_type is not None else "",
            qos=qos,
            node_name=node.name,
            node_namespace=node.namespace,
            gid=self.gid,
        )
        self._events: Channel[EndpointEvent] = Channel(_EVENT_QUEUE_DEPTH)
        self._closed = False
        self.deadline_missed = 0
        self.incompatible: list[EndpointEvent] = []
        self._change: anyio.Event | None = None  # set on the next event (for waiters)

    @property
    def topic(self) -> str:
        """The fully qualified topic name."""
        return self.info.name

    @property
    def closed(self) -> bool:
        """True once closed (explicitly, or with its node)."""
        return self._closed

    def _spec(self) -> EndpointSpec:
        return EndpointSpec(self.info, self.msg_type, self._on_event)

    def _adopt_wire_gid(self, link: object) -> None:
        """Use the GID the transport puts on the wire (rmw_zenoh derives it from the
        endpoint's liveliness token), so that ``gid``, the graph and ``with_info()`` agree."""
        wire = getattr(link, "gid", None)
        if isinstance(wire, bytes) and wire != self.gid:
            self.gid = wire
            self.info = dataclasses.replace(self.info, gid=wire)

    def _on_event(self, event: EndpointEvent) -> None:
        if isinstance(event, (IncompatibleQoS, IncompatibleType)):
            self.incompatible.append(event)
            self._log_incompatible(event)
        if not isinstance(event, RemoteLiveliness):  # internal: becomes LivelinessChanged
            self._events.push(event)
        self._matched_changed(event)
        self._wake_waiters()

    def _wake_waiters(self) -> None:
        change, self._change = self._change, None
        if change is not None:
            change.set()

    def _matched_changed(self, event: EndpointEvent) -> None:
        """Hook for subclasses."""

    def _log_incompatible(self, event: IncompatibleQoS | IncompatibleType) -> None:
        other = "subscription" if self.kind is EndpointKind.PUBLISHER else "publisher"
        if isinstance(event, IncompatibleQoS):
            why = f"incompatible QoS ({event.policy.name}: {event.reason})"
        else:
            why = f"another type ({event.remote.type_name})"
        self.node.logger.warning(
            "%s on %s found a %s of node %s with %s; they do not connect",
            self.kind.value,
            self.topic,
            other,
            event.remote.node_fqn,
            why,
        )

    def events(self) -> AsyncIterator[EndpointEvent]:
        """QoS events of this endpoint (matched, incompatible QoS/type, deadline, liveliness).

        Events are kept in a KEEP_LAST(100) queue from the endpoint's creation on.
        """
        return self._iterate_events()

    async def _iterate_events(self) -> AsyncIterator[EndpointEvent]:
        while True:
            try:
                yield await self._events.get()
            except ClosedError:
                return

    def _emit(self, event: EndpointEvent) -> None:
        self._events.push(event)

    def _check_open(self) -> None:
        if self._closed:
            raise ClosedError(f"the {self.kind.value} on {self.topic} is closed")

    def _close_events(self) -> None:
        self._closed = True
        self._events.close()
        self._wake_waiters()

    def close(self) -> None:
        """Withdraw the endpoint (also done when its node closes)."""
        raise NotImplementedError


class Publisher(_Endpoint, Generic[M]):
    """Publishes messages of one type on one topic (``node.create_publisher``)."""

    kind = EndpointKind.PUBLISHER

    def __init__(self, node: Node, msg_type: type[M], name: str, qos: QoS) -> None:
        super().__init__(node, msg_type, name, qos, _type_name(msg_type))
        self._now_ns = _now_function(node.context.clock)
        self._origin = Origin(self.gid, round(qos.lifespan * NS) if qos.lifespan else 0)
        #: the class publish() accepts without further checks; None once closed or while not
        #: alive (MANUAL_BY_TOPIC), so that the hot path needs a single check
        self._accepts: Any = msg_type
        self._alive = True
        self._waited = False  # publish() waited for room since its last checkpoint
        self._seq = 0
        self.last_publish_ns = self._now_ns()
        #: the one channel samples go to unchanged (an in-process link's only peer), else None
        self._direct: Channel[Sample] | None = None
        self._link: PublisherLink = node.context.transport.create_publisher(self._spec())
        if isinstance(self._link, DirectLink):
            self._link.on_direct_change = self._direct_changed
            self._direct_changed()
        self._adopt_wire_gid(self._link)
        self._origin = Origin(self.gid, self._origin.lifespan_ns)
        if qos.deadline is not None:
            node._spawn_monitor(self._watch_deadline(), f"deadline of publisher {name}")
        if qos.liveliness is Liveliness.MANUAL_BY_TOPIC and qos.liveliness_lease_duration:
            node._spawn_monitor(self._watch_lease(), f"liveliness of publisher {name}")

    def _direct_changed(self) -> None:
        link = self._link
        self._direct = link.direct_channel if isinstance(link, DirectLink) else None

    def _sample(self, msg: Any) -> Sample:
        if type(msg) is not self._accepts:
            self._check_message(msg)
        msg._seal()
        self._seq += 1
        now = self.last_publish_ns = self._now_ns()
        return (msg, now, self._seq, self._origin)

    def _check_message(self, msg: Any) -> None:
        self._check_open()
        if not self._alive:
            self._revive()
        if not isinstance(msg, self.msg_type):  # type: ignore[arg-type]
            raise TypeError(
                f"publisher on {self.topic} publishes {_type_name(self.msg_type)}, "
                f"not {type(msg).__name__}"
            )

    async def publish(self, msg: M) -> None:
        """Publish ``msg`` (sealing it). Waits only under KEEP_ALL backpressure."""
        # the hot path: kept flat on purpose (one frame, no helper calls when all is well);
        # type(x) is cheaper than x.__class__ here
        if type(msg) is not self._accepts:
            self._check_message(msg)
        if type(msg.__pydantic_private__) is not _SealedPrivate:  # type: ignore[attr-defined]
            msg._seal()  # type: ignore[attr-defined]
        seq = self._seq = self._seq + 1
        now = self.last_publish_ns = self._now_ns()
        sample = (msg, now, seq, self._origin)
        channel = self._direct
        if channel is not None:
            # one in-process peer: Channel.offer inlined (see aiorobo._channel)
            items = channel._items
            if len(items) < channel._limit:
                items.append(sample)
            elif channel._evicting:  # full KEEP_LAST: the append pushes the oldest out
                channel.evicted += 1
                items.append(sample)
            elif not channel.offer(sample):  # a reader to wake, KEEP_ALL full, or closed
                # what the link's send() does for its only direct peer, one frame less
                await channel.put(sample)  # waits for room: the scheduler ran meanwhile
                self._waited = True
        else:
            link = self._link
            if not link.blocking:
                link.send_nowait(sample)
            elif not link.try_send(sample):
                await link.send(sample)  # waits for room: the scheduler ran meanwhile
                self._waited = True
        if not seq % CHECKPOINT_EVERY:
            if self._waited:
                self._waited = False
            else:
                await anyio.lowlevel.checkpoint()

    def publish_nowait(self, msg: M) -> None:
        """Publish without waiting; raises :class:`~aiorobo.WouldBlock` if a KEEP_ALL
        subscription is full (nothing is delivered then)."""
        self._check_open()
        try:
            self._link.send_nowait(self._sample(msg))
        except WouldBlock:
            self._seq -= 1
            raise

    def assert_liveliness(self) -> None:
        """Show that the publisher is alive without publishing (MANUAL_BY_TOPIC)."""
        self.last_publish_ns = self._now_ns()
        if not self._alive:
            self._revive()

    def _lose_liveliness(self) -> None:
        """The lease passed without a publish: subscriptions count this publisher not alive
        until it publishes (the next publish takes the slow path, which revives it)."""
        if self._alive and not self._closed:
            self._alive = False
            self._accepts = None
            self._link.set_alive(False)

    def _revive(self) -> None:
        self._alive = True
        self._accepts = self.msg_type
        self._link.set_alive(True)

    @property
    def subscription_count(self) -> int:
        """How many subscriptions are matched."""
        return self._link.matched_count()

    async def wait_for_subscribers(self, count: int = 1, timeout: float | None = None) -> bool:
        """Wait until at least ``count`` subscriptions are matched; False on timeout."""
        return await _wait_until(lambda: self.subscription_count >= count, self, timeout)

    async def _watch_deadline(self) -> None:
        assert self.qos.deadline is not None
        period = round(self.qos.deadline * NS)
        await _watch_period(self, period, DeadlineMissed, lambda: self.last_publish_ns)

    async def _watch_lease(self) -> None:
        assert self.qos.liveliness_lease_duration is not None
        period = round(self.qos.liveliness_lease_duration * NS)
        await _watch_period(
            self, period, LivelinessLost, lambda: self.last_publish_ns, self._lose_liveliness
        )

    def close(self) -> None:
        """Withdraw the publisher (also done when its node closes)."""
        if not self._closed:
            self._accepts = None
            self._link.close()
            self._close_events()
            self.node._forget(self)

    def __repr__(self) -> str:
        return f"<Publisher {self.topic} [{self.info.type_name}] {self.qos!r}>"


class Subscription(_Endpoint, Generic[M]):
    """Receives the messages of one topic: an async iterator (``node.create_subscription``).

    Use ``async with`` to close it at the end of a block, ``async for msg in sub``,
    ``await sub.receive()``, ``sub.receive_nowait()`` or ``sub.with_info()``.
    """

    kind = EndpointKind.SUBSCRIPTION
    _raw = False

    def __init__(self, node: Node, msg_type: Any, name: str, qos: QoS) -> None:
        type_name = "" if msg_type is None else _type_name(msg_type)
        super().__init__(node, msg_type, name, qos, type_name)
        self._now_ns = _now_function(node.context.clock)
        self._channel: Channel[Sample] = Channel(qos.depth, keep_all=qos.keep_all)
        self.expired = 0
        self._alive_gids: set[bytes] = set()
        self._not_alive_gids: set[bytes] = set()
        self._link: SubscriptionLink = node.context.transport.create_subscription(
            self._spec(), self._channel, raw=self._raw
        )
        self._adopt_wire_gid(self._link)
        if qos.deadline is not None:
            node._spawn_monitor(self._watch_deadline(), f"deadline of subscription {name}")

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
            except anyio.WouldBlock:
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

    def __aiter__(self) -> Subscription[M]:
        return self

    async def __anext__(self) -> M:
        # the hot path: Channel.get's ready path, inlined (see aiorobo._channel)
        channel = self._channel
        items = channel._items
        taken = channel.taken
        if items and taken < channel._checkpoint_at:
            channel.taken = taken + 1
            sample = channel._last_taken = items.popleft()
        else:  # empty, a checkpoint due, or a producer waiting for room
            try:
                sample = await channel.get()
            except ClosedError:
                raise StopAsyncIteration from None
        if sample[3].lifespan_ns and self._expired(sample):
            return await self.__anext__()
        return sample[0]  # type: ignore[no-any-return]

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
        )

    @property
    def publisher_count(self) -> int:
        """How many publishers are matched."""
        return self._link.matched_count()

    async def wait_for_publishers(self, count: int = 1, timeout: float | None = None) -> bool:
        """Wait until at least ``count`` publishers are matched; False on timeout."""
        return await _wait_until(lambda: self.publisher_count >= count, self, timeout)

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
        await _watch_period(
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
            self.node._forget(self)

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

    _raw = True

    def __init__(self, node: Node, name: str, qos: QoS, type_name: str | None = None) -> None:
        self._wanted_type = type_name or ""
        self._types: dict[bytes, str] = {}  # before super(): matching already reports events
        super().__init__(node, None, name, qos)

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
        return EndpointSpec(info, None, self._on_event)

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

    async def __anext__(self) -> RawMessage:
        try:
            return (await self._take())[0]  # type: ignore[no-any-return]
        except ClosedError:
            raise StopAsyncIteration from None


async def _watch_period(
    endpoint: _Endpoint,
    period: int,
    event_type: type[Any],
    last_activity: Callable[[], int],
    on_missed: Callable[[], None] | None = None,
) -> None:
    """Emit ``event_type`` each time ``period`` ns pass with no activity (DDS deadline and
    lease semantics: the period restarts at every message)."""
    clock = endpoint.node.context.clock
    count = 0
    missed_since = last_activity()
    due = missed_since + period
    while not endpoint.closed:
        await clock.sleep_until_ns(due)
        last = last_activity()
        if last > missed_since:
            missed_since = last
            due = last + period
            continue
        count += 1
        if event_type is DeadlineMissed:
            endpoint.deadline_missed = count
        endpoint._emit(event_type(count, 1))
        if on_missed is not None:
            on_missed()
        due += period


async def _wait_until(
    condition: Callable[[], bool], endpoint: _Endpoint, timeout: float | None
) -> bool:
    """Wait until ``condition()`` holds, re-checking at each event of the endpoint; False on
    timeout (ClosedError if the endpoint closes meanwhile)."""
    with anyio.move_on_after(timeout):
        while not condition():
            endpoint._check_open()
            if endpoint._change is None:
                endpoint._change = anyio.Event()
            await endpoint._change.wait()
        return True
    return False


def _now_function(clock: Clock) -> Callable[[], int]:
    """The cheapest callable that reads ``clock`` (the builtin itself for the system clock)."""
    if type(clock) is SystemClock:
        return time.time_ns
    return clock.now_ns


def _type_name(msg_type: Any) -> str:
    name = getattr(msg_type, "__ros_type__", None)
    if isinstance(name, str):
        return name
    return f"{msg_type.__module__}/{msg_type.__qualname__}"
