"""Parameter change events as async iterators, on asyncio and trio."""

from __future__ import annotations

import anyio
import pytest

from aiorobo.params import ParameterEvent, ParameterStore

pytestmark = pytest.mark.anyio


async def test_an_iterator_sees_every_change_from_its_creation() -> None:
    store = ParameterStore("/ns/node")
    store.declare("before", 0)
    events = store.changes()
    store.declare("a", 1)
    store.set("a", 2)
    store.set_many({"a": 3, "b": 4}, atomic=True)  # rejected: 'b' is undeclared
    store.undeclare("a")
    received = [await events.__anext__() for _ in range(3)]
    assert received == [
        ParameterEvent(new=(("a", 1),), node="/ns/node"),
        ParameterEvent(changed=(("a", 2),), node="/ns/node"),
        ParameterEvent(deleted=("a",), node="/ns/node"),
    ]
    assert events.receive_nowait() is None
    assert events.dropped == 0


async def test_an_atomic_change_is_one_event() -> None:
    store = ParameterStore("/n", allow_undeclared=True)
    store.declare("a", 1)
    store.declare("d", dynamic_typing=True)
    store.set("d", 1)
    events = store.changes()
    assert store.set_many({"a": 2, "fresh": "x", "d": None}, atomic=True)
    assert await events.__anext__() == ParameterEvent(
        new=(("fresh", "x"),), changed=(("a", 2),), deleted=("d",), node="/n"
    )


async def test_a_waiting_iterator_wakes_when_another_task_sets() -> None:
    store = ParameterStore("/n")
    store.declare("speed", 0.0)
    received: list[ParameterEvent] = []

    async def consume() -> None:
        async for event in store.changes():
            received.append(event)
            if len(received) == 3:
                return

    with anyio.fail_after(2):
        async with anyio.create_task_group() as group:
            group.start_soon(consume)
            await anyio.wait_all_tasks_blocked()  # the consumer waits on an empty buffer
            for value in (1.0, 2.0, 3.0):
                store.set("speed", value)
                await anyio.wait_all_tasks_blocked()  # it took that one
    assert [event.changed for event in received] == [
        (("speed", 1.0),),
        (("speed", 2.0),),
        (("speed", 3.0),),
    ]


async def test_a_slow_iterator_drops_its_oldest_events_and_counts_them() -> None:
    store = ParameterStore("/n")
    store.declare("x", 0)
    slow = store.changes(buffer=3)
    fast = store.changes()
    for value in range(1, 1001):
        assert store.set("x", value)  # never blocks, whoever is behind
    assert slow.dropped == 997
    assert [(await slow.__anext__()).changed for _ in range(3)] == [
        (("x", 998),),
        (("x", 999),),
        (("x", 1000),),
    ]
    assert fast.dropped == 900  # KEEP_LAST 100 by default
    assert (await fast.__anext__()).changed == (("x", 901),)


async def test_several_tasks_each_get_every_event() -> None:
    store = ParameterStore("/n")
    store.declare("x", 0)
    results: dict[int, list[object]] = {}

    async def consume(number: int, task_status: anyio.abc.TaskStatus[None]) -> None:
        async with store.changes() as events:
            task_status.started()
            values: list[object] = []
            async for event in events:
                values.append(event.changed[0][1])
                if len(values) == 5:
                    break
            results[number] = values

    with anyio.fail_after(2):
        async with anyio.create_task_group() as group:
            for number in range(3):
                await group.start(consume, number)
            for value in range(1, 6):
                store.set("x", value)
                if value % 2:
                    await anyio.sleep(0)
    assert results == {n: [1, 2, 3, 4, 5] for n in range(3)}


async def test_closing_ends_iteration_after_the_buffered_events() -> None:
    store = ParameterStore("/n")
    store.declare("x", 0)
    events = store.changes()
    store.set("x", 1)
    await events.aclose()
    store.set("x", 2)  # not delivered any more
    assert [event.changed async for event in events] == [(("x", 1),)]


async def test_closing_wakes_a_waiting_consumer() -> None:
    store = ParameterStore("/n")
    events = store.changes()
    done = anyio.Event()

    async def consume() -> None:
        async for _ in events:
            pass
        done.set()

    with anyio.fail_after(2):
        async with anyio.create_task_group() as group:
            group.start_soon(consume)
            await anyio.wait_all_tasks_blocked()  # the consumer waits for an event
            events.close()
            await done.wait()


async def test_an_abandoned_iterator_is_released() -> None:
    import gc

    store = ParameterStore("/n")
    store.declare("x", 0)
    store.changes()
    gc.collect()
    assert len(store._hub._streams) == 0
    kept = store.changes()
    assert len(store._hub._streams) == 1
    store.set("x", 1)
    assert kept.receive_nowait() is not None


def test_buffer_must_be_positive() -> None:
    with pytest.raises(ValueError, match="buffer must be >= 1"):
        ParameterStore("/n").changes(buffer=0)
