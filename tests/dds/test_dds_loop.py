"""The hand-over from Cyclone's threads to the loop (``LoopCaller``): calls queued from another
thread run on the loop's thread, in order, one wake-up per batch; on asyncio the wake-up is an
eventfd the loop watches, freed on release, after which calls are ignored without error."""

from __future__ import annotations

import functools
import os
import threading

import anyio
import pytest

from aiorobo.transport.dds._loop import LoopCaller

pytestmark = pytest.mark.anyio


@pytest.fixture(params=["asyncio", "trio"])
def anyio_backend(request: pytest.FixtureRequest) -> str:
    return str(request.param)


async def test_calls_from_another_thread_run_on_the_loop_in_order() -> None:
    caller = LoopCaller()
    loop_thread = threading.get_ident()
    ran: list[tuple[int, int]] = []
    done = anyio.Event()

    def record(i: int) -> None:
        ran.append((i, threading.get_ident()))
        if i == 99:
            done.set()

    def queue_all() -> None:
        for i in range(100):
            caller.call_soon(functools.partial(record, i))

    await anyio.to_thread.run_sync(queue_all)
    with anyio.fail_after(30):
        await done.wait()
    assert [i for i, _ in ran] == list(range(100))
    assert {thread for _, thread in ran} == {loop_thread}
    caller.release()


async def test_a_failing_call_is_logged_and_the_next_ones_run(
    caplog: pytest.LogCaptureFixture,
) -> None:
    caller = LoopCaller()
    done = anyio.Event()

    def fail() -> None:
        raise ValueError("boom")

    def queue() -> None:
        caller.call_soon(fail)
        caller.call_soon(done.set)

    await anyio.to_thread.run_sync(queue)
    with anyio.fail_after(30):
        await done.wait()
    assert "a DDS event handler failed" in caplog.text
    caller.release()


@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_asyncio_wakes_through_an_eventfd_that_release_frees() -> None:
    caller = LoopCaller()
    fd = caller.wake_fd
    assert fd >= 0
    os.fstat(fd)  # open
    done = anyio.Event()
    await anyio.to_thread.run_sync(caller.call_soon, done.set)
    with anyio.fail_after(30):
        await done.wait()
    caller.release()
    assert caller.wake_fd == -1
    with pytest.raises(OSError):
        os.fstat(fd)
    ran: list[int] = []
    # after release (the participant deleted) a late call is dropped, without raising
    await anyio.to_thread.run_sync(caller.call_soon, lambda: ran.append(1))
    await anyio.sleep(0)
    assert ran == []
