"""Zenoh subscriptions fed by a handler pump: exact drop counts, KEEP_ALL stalls, clean close."""

from __future__ import annotations

import threading
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import anyio
import pytest

from aiorobo import Context, History, Node, QoS, TransportError
from aiorobo.testing import wait_until
from aiorobo.transport.zenoh._pump import HandlerPump
from interfaces.std_msgs.msg import String
from tests.zenoh.zenoh_helpers import zenoh_options

pytestmark = pytest.mark.anyio
WAIT = 5.0


@asynccontextmanager
async def sessions(router: str, **extra: Any) -> AsyncIterator[tuple[Context, Context]]:
    options = {**zenoh_options(router), **extra}
    async with Context("zenoh", **options) as a, Context("zenoh", **options) as b:
        yield a, b


async def settle(sub: Any, total: int) -> None:
    """Wait until each of ``total`` messages is taken, queued or counted as dropped."""

    def settled() -> bool:
        stats = sub.statistics()
        return bool(stats.taken + stats.queued + stats.dropped >= total)

    await wait_until(settled)


async def test_a_burst_in_one_session_is_counted_exactly(router: str) -> None:
    """The ring overflows before the loop first looks at it: every loss is still counted."""
    async with (
        Context("zenoh", **zenoh_options(router)) as ctx,
        Node("burst", context=ctx) as node,
    ):
        pub = node.create_publisher(String, "burst", qos=10)
        sub = node.create_subscription(String, "burst", qos=5)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        for n in range(500):  # no await: the pump cannot run in between
            pub.publish_nowait(String(data=str(n)))
        await settle(sub, 500)
        stats = sub.statistics()
        got = [sub.receive_nowait().data for _ in range(stats.queued)]
        assert got == [str(n) for n in range(495, 500)]
        assert sub.statistics().dropped == 495


async def test_keep_last_losses_between_sessions_add_up(router: str) -> None:
    async with (
        sessions(router) as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(String, "many", qos=100)
        sub = listener.create_subscription(String, "many", qos=3)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        # Zenoh routes to the subscription once its declaration reached the publisher's
        # session, which may be later than the graph shows it: start once one got through
        await pub.publish(String(data="first"))
        with anyio.fail_after(WAIT):
            assert (await sub.receive()).data == "first"
        for n in range(2000):
            await pub.publish(String(data=str(n)))
        # the network may lose the last ones too (Zenoh's DROP congestion control, as for
        # rmw_zenoh's KEEP_LAST): a gap shows once a later message arrives
        await anyio.sleep(0.3)
        await pub.publish(String(data="2000"))
        await settle(sub, 2002)
        stats = sub.statistics()
        got = [sub.receive_nowait().data for _ in range(stats.queued)]
        assert got[-1] == "2000"
        assert stats.taken + stats.queued + stats.dropped == 2002
        assert [int(x) for x in got] == sorted(int(x) for x in got)


async def test_keep_all_stream_keeps_order_and_loses_nothing(router: str) -> None:
    qos = QoS(depth=20, history=History.KEEP_ALL)
    async with (
        sessions(router) as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(String, "stream", qos=qos)
        sub = listener.create_subscription(String, "stream", qos=qos)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        got: list[int] = []

        async def read() -> None:
            async for msg in sub:
                got.append(int(msg.data))
                if len(got) == 3000:
                    return

        with anyio.fail_after(WAIT * 3):
            async with anyio.create_task_group() as tg:
                tg.start_soon(read)
                for n in range(3000):
                    await pub.publish(String(data=str(n)))
        assert got == list(range(3000))
        assert sub.statistics().dropped == 0


async def test_a_stalled_keep_all_reader_does_not_stall_the_session(router: str) -> None:
    """A KEEP_ALL subscription nobody reads holds Zenoh back for ``keep_all_wait`` only; then
    it drops (and counts) what comes, and the session's other subscriptions still receive."""
    stalled_qos = QoS(depth=3, history=History.KEEP_ALL)
    async with (
        sessions(router, keep_all_wait=0.3) as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(String, "stalled", qos=QoS(depth=3))
        other_pub = talker.create_publisher(String, "alive", qos=10)
        stalled = listener.create_subscription(String, "stalled", qos=stalled_qos)
        alive = listener.create_subscription(String, "alive", qos=10)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        assert await other_pub.wait_for_subscribers(1, timeout=WAIT)
        for n in range(40):
            await pub.publish(String(data=str(n)))
        await anyio.sleep(0.1)
        await other_pub.publish(String(data="still here"))
        with anyio.fail_after(WAIT):
            assert (await alive.receive()).data == "still here"
        await settle(stalled, 40)
        stats = stalled.statistics()
        assert stats.queued == 3 and stats.dropped > 0
        assert stats.queued + stats.dropped == 40


async def test_closing_a_subscription_ends_its_waiter_thread(router: str) -> None:
    async with Context("zenoh", **zenoh_options(router)) as ctx, Node("n", context=ctx) as node:
        before = threading.active_count()
        subs = [node.create_subscription(String, f"t{i}", qos=5) for i in range(3)]
        pumps = [s._link.pump for s in subs]  # type: ignore[attr-defined]
        assert all(isinstance(p, HandlerPump) and p.alive for p in pumps)
        for s in subs:
            s.close()
        await wait_until(lambda: not any(p.alive for p in pumps))
        assert threading.active_count() <= before


async def test_busy_poll_delivers_in_order_and_parks_again(router: str) -> None:
    """With busy_poll the loop keeps polling after a sample; once the window passes without
    one, the pump parks on its waiter thread again."""
    async with (
        sessions(router, busy_poll=0.05) as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(String, "polled", qos=10)
        sub = listener.create_subscription(String, "polled", qos=10)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        pump = sub._link.pump  # type: ignore[attr-defined]
        got = []
        with anyio.fail_after(WAIT):
            for n in range(20):
                await pub.publish(String(data=str(n)))
                got.append((await sub.receive()).data)
        assert got == [str(n) for n in range(20)]
        await wait_until(pump._resume.is_set)  # the waiter was let go: back in recv()
        await pub.publish(String(data="after"))
        with anyio.fail_after(WAIT):
            assert (await sub.receive()).data == "after"


@pytest.mark.parametrize("bad", [-0.1, 1.5])
async def test_busy_poll_out_of_range_is_refused(router: str, bad: float) -> None:
    with pytest.raises(TransportError, match="busy_poll"):
        async with Context("zenoh", **zenoh_options(router), busy_poll=bad):
            pass


class _Handler:
    """A stand-in for a Zenoh ring handler holding ``items`` (``recv`` blocks until closed)."""

    def __init__(self, items: list[int]) -> None:
        self.items = list(items)
        self.closed = threading.Event()
        self.taken_at_most = 0  # the most samples taken in one pump turn (set by the test)

    def recv(self) -> int:
        if self.items:
            return self.items.pop(0)
        self.closed.wait()
        raise RuntimeError("closed")

    def try_recv(self) -> int | None:
        return self.items.pop(0) if self.items else None


async def _pump_into_channel(count: int, slow_reader: float) -> tuple[list[int], int]:
    """Pump ``count`` ready samples into a KEEP_LAST(10) channel while a reader takes them;
    return what the reader got (until the handler is empty and the channel drained) and how
    many the channel pushed out."""
    from aiorobo._channel import Channel

    channel: Channel[int] = Channel(10)
    handler = _Handler(list(range(count)))
    drained = anyio.Event()

    def deliver(item: int) -> None:
        channel.offer(item)
        if item == count - 1:
            drained.set()

    pump = HandlerPump(
        handler,
        deliver,
        name="test-pump",
        room=channel.room,
        keep_last=True,
        slow_reader=slow_reader,
    )
    got: list[int] = []
    try:
        with anyio.fail_after(WAIT):
            while not (drained.is_set() and not len(channel)):
                got.append(await channel.get())
    finally:
        pump.close()
        handler.closed.set()
    return got, channel.evicted


async def test_keep_last_pump_moves_no_more_than_a_keeping_up_reader_has_room_for(
    anyio_backend: str,
) -> None:
    """While the reader keeps up, what would push queued samples out waits in the handler (in
    Zenoh: the ring, which drops in Rust): the reader gets every sample, none is evicted."""
    if anyio_backend == "trio":  # trio runs the pump's next turn before the reader's: a full
        pytest.skip("queue then gets a whole batch (the newest), as a reader that is not reading")
    got, evicted = await _pump_into_channel(2000, slow_reader=float("inf"))
    assert got == list(range(2000))
    assert evicted == 0


async def test_keep_last_pump_gives_a_slow_reader_the_newest() -> None:
    """A slow reader gets whole batches: its queue keeps the newest and counts the rest."""
    got, evicted = await _pump_into_channel(200, slow_reader=0.0)
    assert got[-1] == 199 and got == sorted(got)
    assert evicted > 0 and len(got) + evicted == 200


async def test_large_samples_are_taken_a_few_at_a_time() -> None:
    """Samples whose sizes add up to BYTES_BUDGET end a pump turn: the reader runs (and frees
    their buffers) before more are taken, all of them in order."""
    from aiorobo._channel import Channel
    from aiorobo.transport.zenoh._pump import BYTES_BUDGET

    count = 40
    channel: Channel[int] = Channel(count, keep_all=True)
    handler = _Handler(list(range(count)))
    queued: list[int] = []

    def deliver(item: int) -> int:
        channel.offer(item)
        queued.append(len(channel))
        return BYTES_BUDGET // 2  # two per turn

    pump = HandlerPump(handler, deliver, name="test-pump", room=channel.room)
    got: list[int] = []
    try:
        with anyio.fail_after(WAIT):
            while len(got) < count:
                got.append(await channel.get())
    finally:
        pump.close()
        handler.closed.set()
    assert got == list(range(count))
    assert max(queued) < count  # not all in one turn
