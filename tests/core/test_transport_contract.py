"""The transport contract tested directly: a sink of one's own, specs with codecs, links."""

from __future__ import annotations

from typing import Any

import pytest

from aiorobo import AioroboError, QoS, WouldBlock, serialize
from aiorobo._channel import Channel, SampleReader
from aiorobo.events import EndpointEvent, EndpointInfo, EndpointKind, Matched
from aiorobo.qos import History
from aiorobo.transport import (
    Codec,
    EndpointSpec,
    Origin,
    Sample,
    Sink,
    Transport,
    new_gid,
)
from aiorobo.transport.memory import MemoryTransport
from interfaces.std_msgs.msg import String as Text

pytestmark = pytest.mark.anyio


class ListSink:
    """The smallest sink: a bounded list (KEEP_ALL semantics)."""

    def __init__(self, depth: int) -> None:
        self.depth = depth
        self.items: list[Any] = []
        self.lost = 0
        self.closed = False

    def offer(self, item: Any) -> bool:
        if len(self.items) >= self.depth:
            return False
        self.items.append(item)
        return True

    def room(self) -> int:
        return self.depth - len(self.items)

    def count_lost(self, n: int = 1) -> None:
        self.lost += n

    async def put(self, item: Any) -> None:
        assert self.offer(item)


def _codec() -> Codec:
    from aiorobo import deserialize

    return Codec(serialize, lambda data: deserialize(data, Text))


def _spec(
    kind: EndpointKind, qos: QoS, events: list[EndpointEvent], *, raw: bool = False
) -> EndpointSpec:
    info = EndpointInfo(
        kind, "/t", "std_msgs/msg/String", Text.__ros_hash__, qos, "n", "/", new_gid()
    )
    return EndpointSpec(info, events.append, message=None if raw else _codec())


def _sample(text: str, seq: int = 1) -> Sample:
    msg = Text(data=text)
    msg._seal()
    return (msg, 1, seq, Origin(b"\x01" * 16))


def test_the_channel_is_a_sink_with_one_write_path() -> None:
    channel: Channel[int] = Channel(2, keep_all=True)
    assert isinstance(channel, Sink)
    assert channel.room() == 2
    assert channel.offer(1) and channel.offer(2)
    assert channel.room() == 0
    assert not channel.offer(3)  # KEEP_ALL full: refused, nothing added
    assert len(channel) == 2
    with pytest.raises(WouldBlock):
        channel.push(3)
    channel.count_lost(4)
    assert (channel.received, channel.dropped) == (2, 4)
    channel.close()
    assert channel.closed and channel.offer(5)  # a closed sink discards
    assert channel.drain() == [1, 2]


def test_keep_last_offers_always_succeed_and_count_evictions() -> None:
    channel: Channel[int] = Channel(2)
    assert all(channel.offer(n) for n in range(5))
    assert channel.drain() == [3, 4]
    assert (channel.received, channel.dropped) == (5, 3)


def test_get_nowait_raises_aiorobos_wouldblock() -> None:
    channel: Channel[int] = Channel(1)
    with pytest.raises(WouldBlock) as caught:
        channel.get_nowait()
    assert isinstance(caught.value, AioroboError)


def test_memory_links_deliver_into_a_sink_of_ones_own() -> None:
    transport: Transport = MemoryTransport()
    pub_events: list[EndpointEvent] = []
    sub_events: list[EndpointEvent] = []
    typed, raw = ListSink(4), ListSink(4)
    link = transport.create_publisher(_spec(EndpointKind.PUBLISHER, QoS(), pub_events))
    transport.create_subscription(_spec(EndpointKind.SUBSCRIPTION, QoS(), sub_events), typed)
    transport.create_subscription(_spec(EndpointKind.SUBSCRIPTION, QoS(), [], raw=True), raw)
    assert link.matched_count() == 2
    assert [type(e) for e in pub_events] == [Matched, Matched]
    assert isinstance(sub_events[0], Matched) and sub_events[0].current_count == 1
    sample = _sample("hello")
    link.send_nowait(sample)
    assert typed.items[0] is sample  # zero copy: the very sample
    assert raw.items[0][0] == serialize(sample[0])  # raw: the CDR bytes
    assert raw.items[0][1:] == sample[1:]


def test_a_direct_sink_and_keep_all_backpressure() -> None:
    transport = MemoryTransport()
    link = transport.create_publisher(_spec(EndpointKind.PUBLISHER, QoS(), []))
    changes: list[Sink | None] = []
    link.on_direct_change = lambda: changes.append(link.direct)
    keep_all = QoS(depth=1, history=History.KEEP_ALL)
    sink = ListSink(1)
    sub = transport.create_subscription(_spec(EndpointKind.SUBSCRIPTION, keep_all, []), sink)
    assert link.direct is sink and changes == [sink]  # one peer, nothing to transform
    assert link.blocking
    link.send_nowait(_sample("a"))
    assert not link.try_send(_sample("b", 2))
    with pytest.raises(WouldBlock):
        link.send_nowait(_sample("c", 3))
    assert [s[0].data for s in sink.items] == ["a"]  # nothing else delivered
    sub.close()
    assert link.direct is None and link.matched_count() == 0 and not link.blocking


async def test_memory_cdr_round_trips_through_the_specs_codec() -> None:
    transport = MemoryTransport(cdr=True)
    link = transport.create_publisher(_spec(EndpointKind.PUBLISHER, QoS(), []))
    sink = ListSink(2)
    transport.create_subscription(_spec(EndpointKind.SUBSCRIPTION, QoS(), []), sink)
    assert link.direct is None  # every sample is transformed
    sample = _sample("copy")
    await link.send(sample)
    assert sink.items[0][0] == sample[0] and sink.items[0][0] is not sample[0]


async def test_the_sample_reader_yields_payloads_and_skips_expired_ones() -> None:
    channel: Channel[Sample] = Channel(4)
    stale = Origin(b"\x02" * 16, lifespan_ns=1)
    for n, origin in enumerate([Origin(b"\x01" * 16), stale, Origin(b"\x01" * 16)]):
        channel.offer((n, 0, n + 1, origin))
    channel.close()
    reader = SampleReader(channel, lambda sample: sample[3] is stale)
    assert [payload async for payload in reader] == [0, 2]
    assert channel.taken == 3
