"""Publishers: the sending side of a topic.

A :class:`Publisher` seals each message and hands one shared sample to the transport (zero
copy in process); lifespan, deadline and liveliness QoS are applied on the node's clock.
"""

from __future__ import annotations

from typing import Any, Generic, TypeVar

from aiorobo._channel import CHECKPOINT_EVERY, Channel
from aiorobo._endpoint import (
    Endpoint,
    EndpointOwner,
    now_function,
    type_name_of,
    wait_until,
    watch_period,
)
from aiorobo._errors import WouldBlock
from aiorobo._message import _SealedPrivate
from aiorobo._wakeups import yield_counted
from aiorobo.events import DeadlineMissed, EndpointKind, LivelinessLost
from aiorobo.qos import Liveliness, QoS
from aiorobo.transport import Origin, PublisherLink, Sample, Sink

__all__ = ["Publisher"]

M = TypeVar("M")
NS = 1_000_000_000


class Publisher(Endpoint, Generic[M]):
    """Publishes messages of one type on one topic (``node.create_publisher``)."""

    kind = EndpointKind.PUBLISHER

    def __init__(self, owner: EndpointOwner, msg_type: type[M], name: str, qos: QoS) -> None:
        super().__init__(owner, msg_type, name, qos, type_name_of(msg_type))
        self._now_ns = now_function(owner.clock)
        self._origin = Origin(self.gid, round(qos.lifespan * NS) if qos.lifespan else 0)
        #: the class publish() accepts without further checks; None once closed or while not
        #: alive (MANUAL_BY_TOPIC), so that the hot path needs a single check
        self._accepts: Any = msg_type
        self._alive = True
        self._waited = False  # publish() waited for room since its last checkpoint
        self._seq = 0
        self.last_publish_ns = self._now_ns()
        #: the one channel samples go to unchanged (an in-process link's only peer), else None
        self._direct: Sink | None = None
        #: the same, when it is the runtime's own Channel (offered to inline), else None
        self._direct_channel: Channel[Any] | None = None
        self._link: PublisherLink = owner.transport.create_publisher(self._spec())
        self._link.on_direct_change = self._direct_changed
        self._direct_changed()
        self._adopt_wire_gid(self._link)
        self._origin = Origin(self.gid, self._origin.lifespan_ns)
        if qos.deadline is not None:
            owner.spawn_monitor(self._watch_deadline(), f"deadline of publisher {name}")
        if qos.liveliness is Liveliness.MANUAL_BY_TOPIC and qos.liveliness_lease_duration:
            owner.spawn_monitor(self._watch_lease(), f"liveliness of publisher {name}")

    def _direct_changed(self) -> None:
        direct = self._direct = self._link.direct
        self._direct_channel = direct if type(direct) is Channel else None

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
                f"publisher on {self.topic} publishes {type_name_of(self.msg_type)}, "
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
        channel = self._direct_channel
        if channel is not None:
            # one in-process peer: the zero-copy path, Channel.offer's first branches inline
            items = channel.items
            if len(items) < channel.limit:
                items.append(sample)
            elif channel.evicting:  # full KEEP_LAST: the append pushes the oldest out
                channel.evicted += 1
                items.append(sample)
            elif not channel.offer(sample):  # a reader to wake, KEEP_ALL full, or closed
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
                await yield_counted()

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
        return await wait_until(lambda: self.subscription_count >= count, self, timeout)

    async def _watch_deadline(self) -> None:
        assert self.qos.deadline is not None
        period = round(self.qos.deadline * NS)
        await watch_period(self, period, DeadlineMissed, lambda: self.last_publish_ns)

    async def _watch_lease(self) -> None:
        assert self.qos.liveliness_lease_duration is not None
        period = round(self.qos.liveliness_lease_duration * NS)
        await watch_period(
            self, period, LivelinessLost, lambda: self.last_publish_ns, self._lose_liveliness
        )

    def close(self) -> None:
        """Withdraw the publisher (also done when its node closes)."""
        if not self._closed:
            self._accepts = None
            self._link.close()
            self._close_events()
            self.owner.forget(self)

    def __repr__(self) -> str:
        return f"<Publisher {self.topic} [{self.info.type_name}] {self.qos!r}>"
