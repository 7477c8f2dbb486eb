"""Busy polling (``busy_poll``) for a service reply.

Between two looks the loop gives its core away
(:func:`aiorobo.transport._cores.yield_core`).

A service reply handed over by a Python callback needs the GIL on Zenoh's thread, which a busy
loop holds most of the time. A get whose replies go into a channel
(``zenoh.handlers.FifoChannel``) is filled in Rust without the GIL; :func:`first_reply` looks
into it for ``busy_poll`` seconds, then waits for it in a worker thread (GIL released), so a
slow server costs a thread, not a busy core.
"""

from __future__ import annotations

import math
import time
from collections.abc import Awaitable, Callable
from typing import Any

import anyio
import sniffio
import zenoh

from aiorobo.transport._cores import yield_core

__all__ = ["TIMED_OUT", "first_reply"]

#: what :func:`first_reply` returns when its deadline passed first
TIMED_OUT: Any = object()


def _sleeper() -> Callable[[float], Awaitable[Any]]:
    """The running library's own ``sleep`` (``sleep(0)`` is a checkpoint; anyio's goes through
    its backend lookup on every call)."""
    library = sniffio.current_async_library()
    if library == "asyncio":
        import asyncio

        return asyncio.sleep
    if library == "trio":
        import trio

        return trio.sleep
    return anyio.sleep


def _wait(replies: Any) -> Any:
    try:
        return replies.recv()
    except zenoh.ZError:  # the query ended (answered by none, timed out or cancelled)
        return None


async def first_reply(
    replies: Any,
    busy_poll: float,
    given_up: Callable[[], bool],
    waiters: anyio.CapacityLimiter | None = None,
    deadline: float = math.inf,
) -> Any:
    """The first reply in ``replies`` (a get's channel handler), None when the query ended
    without one or ``given_up()`` became true (the call was failed meanwhile), or
    :data:`TIMED_OUT` once ``time.monotonic()`` reached ``deadline``. After ``busy_poll``
    seconds it waits in a worker thread, one of ``waiters`` (so that long calls, an action's
    result, do not take the threads of the default pool)."""
    try_recv, sleep = replies.try_recv, _sleeper()
    polling_ends = time.monotonic() + busy_poll
    while True:
        try:
            reply = try_recv()
        except zenoh.ZError:  # the query ended without a reply
            return None
        if reply is not None:
            return reply
        if given_up():
            return None
        now = time.monotonic()
        if now >= deadline:
            return TIMED_OUT
        if now >= polling_ends:
            with anyio.move_on_after(deadline - now):
                return await anyio.to_thread.run_sync(
                    _wait, replies, abandon_on_cancel=True, limiter=waiters
                )
            return TIMED_OUT
        yield_core()
        await sleep(0)
