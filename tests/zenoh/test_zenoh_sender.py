"""The KEEP_ALL publisher's sender thread: order, backpressure at half, flush on close."""

from __future__ import annotations

import threading

import anyio
import pytest

from aiorobo.transport.zenoh._sender import PutSender

pytestmark = pytest.mark.anyio


class BlockedPut:
    """A put that waits (as a BLOCK put waits for the network) until released."""

    def __init__(self) -> None:
        self.release = threading.Event()
        self.started = threading.Event()
        self.put: list[bytes] = []

    def __call__(self, payload: bytes, *, attachment: bytes) -> None:
        self.started.set()
        self.release.wait(10)
        self.put.append(payload)


async def test_a_full_queue_waits_until_it_is_back_at_half_and_keeps_order() -> None:
    put = BlockedPut()
    finished = threading.Event()
    sender = PutSender(put, finished.set, max_count=10, name="test-sender")
    accepted = 0
    while sender.offer(str(accepted).encode(), b""):
        accepted += 1
    # one in the blocked put at most, ten queued: the eleventh or twelfth is refused
    assert accepted in (10, 11) and not sender.offer(b"x", b"")
    room = anyio.Event()

    async def wait() -> None:
        await sender.wait_for_room()
        room.set()

    async with anyio.create_task_group() as group:
        group.start_soon(wait)
        await anyio.sleep(0.05)
        assert not room.is_set()  # nothing left the queue: still waiting
        put.release.set()
        with anyio.fail_after(10):
            await room.wait()
        assert sender.queued <= 5
    while sender.offer(str(accepted).encode(), b""):
        accepted += 1
        if accepted == 40:
            break
    sender.close()
    assert await anyio.to_thread.run_sync(sender.flush, 10.0)
    assert finished.is_set() and sender.finished
    assert put.put == [str(n).encode() for n in range(accepted)]


async def test_close_before_any_sample_finishes_at_once() -> None:
    finished = threading.Event()
    sender = PutSender(BlockedPut(), finished.set, max_count=4, name="test-sender")
    sender.close()
    assert finished.is_set() and sender.flush(0.0)
    assert not sender.offer(b"late", b"")


async def test_a_busy_polling_loop_caller_runs_calls_from_other_threads_in_order() -> None:
    from aiorobo.transport.zenoh._bridge import LoopCaller

    caller = LoopCaller(busy_poll=0.05)
    seen: list[int] = []
    done = anyio.Event()

    def call(n: int) -> None:
        seen.append(n)
        if n == 49:
            done.set()

    def produce() -> None:
        for n in range(50):
            caller.call_soon(lambda n=n: call(n))  # type: ignore[misc]
            if n % 10 == 0:
                threading.Event().wait(0.01)  # gaps: some calls land while the loop polls

    await anyio.to_thread.run_sync(produce)
    with anyio.fail_after(10):
        await done.wait()
    assert seen == list(range(50))
