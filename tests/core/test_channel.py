"""The bounded channel: KEEP_LAST drops, KEEP_ALL backpressure, fairness, closing."""

from __future__ import annotations

import asyncio
from types import SimpleNamespace
from typing import Any

import anyio
import pytest

from aiorobo import WouldBlock
from aiorobo._channel import CHECKPOINT_EVERY, Channel, SampleReader
from aiorobo._errors import ClosedError
from aiorobo._wakeups import IN_FLIGHT

pytestmark = pytest.mark.anyio


async def test_keep_last_drops_oldest_and_counts() -> None:
    channel: Channel[int] = Channel(3)
    for i in range(10):
        channel.push(i)
    assert channel.dropped == 7
    assert channel.received == 10
    assert [await channel.get() for _ in range(3)] == [7, 8, 9]


async def test_keep_all_push_on_full_raises() -> None:
    channel: Channel[int] = Channel(2, keep_all=True)
    channel.push(1)
    channel.push(2)
    with pytest.raises(WouldBlock):
        channel.push(3)
    assert channel.dropped == 0 and len(channel) == 2


async def test_keep_all_put_waits_for_room() -> None:
    channel: Channel[int] = Channel(2, keep_all=True)
    done: list[int] = []

    async def producer() -> None:
        for i in range(6):
            await channel.put(i)
            done.append(i)

    async with anyio.create_task_group() as tg:
        tg.start_soon(producer)
        await anyio.wait_all_tasks_blocked()  # the producer waits for room
        assert len(channel) == 2 and done == [0, 1]
        got = [await channel.get() for _ in range(6)]
    assert got == list(range(6))
    assert channel.dropped == 0


async def test_get_waits_then_receives() -> None:
    channel: Channel[str] = Channel(5)
    result: list[str] = []

    async def reader() -> None:
        result.append(await channel.get())

    async with anyio.create_task_group() as tg:
        tg.start_soon(reader)
        await anyio.wait_all_tasks_blocked()  # the reader waits on the empty channel
        channel.push("x")
    assert result == ["x"]


async def test_close_wakes_reader_with_closed_error() -> None:
    channel: Channel[int] = Channel(5)

    async def reader() -> None:
        with pytest.raises(ClosedError):
            await channel.get()

    async with anyio.create_task_group() as tg:
        tg.start_soon(reader)
        await anyio.wait_all_tasks_blocked()  # the reader waits on the empty channel
        channel.close()


async def test_close_drains_first() -> None:
    channel: Channel[int] = Channel(5)
    channel.push(1)
    channel.close()
    channel.push(2)  # ignored once closed
    assert await channel.get() == 1
    with pytest.raises(ClosedError):
        await channel.get()


async def test_busy_reader_yields_to_other_tasks() -> None:
    channel: Channel[int] = Channel(10 * CHECKPOINT_EVERY)
    for i in range(10 * CHECKPOINT_EVERY):
        channel.push(i)
    ticks = 0

    async def other() -> None:
        nonlocal ticks
        while True:
            ticks += 1
            await anyio.sleep(0)

    async with anyio.create_task_group() as tg:
        tg.start_soon(other)
        await anyio.sleep(0)
        before = ticks
        for _ in range(10 * CHECKPOINT_EVERY):
            await channel.get()
        assert ticks - before >= 5
        tg.cancel_scope.cancel()


async def test_cancelled_put_passes_wakeup_on() -> None:
    channel: Channel[int] = Channel(1, keep_all=True)
    channel.push(0)
    with anyio.move_on_after(0.01):
        await channel.put(1)
    assert len(channel) == 1
    assert await channel.get() == 0
    await channel.put(2)
    assert await channel.get() == 2


def test_waits_on_loops_run_one_after_another() -> None:
    """A reader's wait belongs to the loop that runs it, also after another loop (or trio) ran
    in the same thread."""

    async def one_wait() -> int:
        channel: Channel[int] = Channel(2)
        got: list[int] = []

        async def reader() -> None:
            got.append(await channel.get())

        async with anyio.create_task_group() as tg:
            tg.start_soon(reader)
            await anyio.wait_all_tasks_blocked()  # the reader waits on the empty channel
            channel.push(7)
        return got[0]

    for backend in ("asyncio", "trio", "asyncio", "asyncio"):
        assert anyio.run(one_wait, backend=backend) == 7


def _sample(payload: int) -> tuple[int, int, int, Any]:
    """A transport sample as a subscription's channel holds it (no lifespan)."""
    return (payload, 0, payload, SimpleNamespace(lifespan_ns=0))


async def test_sample_reader_waits_for_each_item_and_ends_when_closed() -> None:
    """A subscription's ``async for`` waits on the empty channel itself: each offer wakes it
    (counted in flight until it runs), and closing ends the iteration once drained."""
    channel: Channel[Any] = Channel(4)
    reader = SampleReader(channel, lambda sample: False)
    got: list[int] = []
    woken: list[bool] = []

    async def read() -> None:
        async for payload in reader:
            got.append(payload)

    async with anyio.create_task_group() as tg:
        tg.start_soon(read)
        for i in range(3):
            await anyio.wait_all_tasks_blocked()  # the reader waits on the empty channel
            channel.push(_sample(i))
            woken.append(not IN_FLIGHT.idle())  # its wake-up is in flight until it runs
        await anyio.wait_all_tasks_blocked()
        channel.push(_sample(3))
        channel.close()
    assert got == [0, 1, 2, 3] and woken == [True, True, True]
    assert IN_FLIGHT.idle()


def test_sample_reader_cancelled_after_its_wake_up_gives_it_back() -> None:
    """A reader woken by an offer, then cancelled before it ran (asyncio's task.cancel():
    anyio's scopes wait for a woken task to run), leaves nothing in flight (a replay would
    wait for it forever), and the item stays for the next read."""

    async def woken_then_cancelled() -> None:
        channel: Channel[Any] = Channel(4)
        reader = SampleReader(channel, lambda sample: False)
        task = asyncio.ensure_future(reader.__anext__())
        await asyncio.sleep(0)  # it waits on the empty channel
        channel.push(_sample(5))  # wakes it...
        assert not IN_FLIGHT.idle()
        task.cancel()  # ...and it is cancelled before it runs
        with pytest.raises(asyncio.CancelledError):
            await task
        assert IN_FLIGHT.idle()
        assert await reader.__anext__() == 5

    asyncio.run(woken_then_cancelled())


async def test_sample_reader_cancelled_while_waiting_counts_no_later_offer() -> None:
    channel: Channel[Any] = Channel(4)
    reader = SampleReader(channel, lambda sample: False)
    with anyio.move_on_after(0.01):
        await reader.__anext__()
    channel.push(_sample(6))  # nobody waits: nothing is counted in flight
    assert IN_FLIGHT.idle()
    assert await reader.__anext__() == 6
