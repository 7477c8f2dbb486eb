"""Handing work from Zenoh's threads to the event loop, in batches.

Zenoh calls back on its own threads, which must never touch a subscription's sink or any
other loop-owned object. Each bridge keeps a thread-safe deque and asks the loop for ONE
wake-up when the deque goes from empty to non-empty (asyncio ``loop.call_soon_threadsafe``,
trio ``TrioToken.run_sync_soon``, whichever runs the code that created the bridge); the loop
then drains everything that arrived meanwhile.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import NamedTuple

import sniffio

from aiorobo.transport._cores import yield_core

__all__ = ["LoopCaller", "LoopSchedulers", "loop_scheduler"]

_log = logging.getLogger("aiorobo.transport.zenoh")

Scheduler = Callable[[Callable[[], None]], None]
#: how long (s) the loop waits, GIL released, before looking again after a batch (asyncio)
LINGER = 0.0001


class LoopSchedulers(NamedTuple):
    """Ways to have the running loop call ``fn()``."""

    #: soon, from any thread
    threadsafe: Scheduler
    #: after the callbacks and tasks that are ready now, from the loop's own thread
    soon: Scheduler
    #: after :data:`LINGER` seconds on asyncio (soon on trio), from the loop's own thread
    later: Scheduler


def loop_scheduler() -> LoopSchedulers:
    """The running loop's schedulers (asyncio ``call_soon_threadsafe``/``call_soon``/
    ``call_later``, trio ``TrioToken.run_sync_soon``)."""
    if sniffio.current_async_library() == "trio":
        import trio

        token = trio.lowlevel.current_trio_token()

        def schedule_trio(fn: Callable[[], None]) -> None:
            token.run_sync_soon(fn)

        return LoopSchedulers(schedule_trio, schedule_trio, schedule_trio)
    import asyncio

    loop = asyncio.get_running_loop()

    def threadsafe(fn: Callable[[], None]) -> None:
        loop.call_soon_threadsafe(fn)

    def soon(fn: Callable[[], None]) -> None:
        loop.call_soon(fn)

    def later(fn: Callable[[], None]) -> None:
        loop.call_later(LINGER, fn)

    return LoopSchedulers(threadsafe, soon, later)


class _Waker:
    """One loop wake-up per batch: ``wake()`` schedules ``run`` unless it is already due.

    After a batch of several items the waker stays due for :data:`LINGER` and looks again on
    the loop's own thread: a steady stream then costs no cross-thread wake-up per sample, while
    single items (request/reply traffic) wake the loop at once.
    ``run`` executes as a bare loop callback; on asyncio no task is current there, so the
    library name is set for sniffio (and anyio) while it runs.
    """

    def __init__(
        self, run: Callable[[], int], has_work: Callable[[], bool], busy_poll: float = 0.0
    ) -> None:
        schedulers = loop_scheduler()
        self._schedule, self._schedule_local = schedulers.threadsafe, schedulers.later
        self._soon = schedulers.soon
        self._busy_poll = busy_poll
        self._poll_until = 0.0
        self._library = sniffio.current_async_library()
        self._run = run
        self._has_work = has_work
        self._due = False
        self.loop_thread = threading.get_ident()

    def wake(self) -> None:
        if self._due:
            return
        self._due = True
        try:
            self._schedule(self._fire)
        except RuntimeError:  # the loop is closed (trio's RunFinishedError is one too)
            self._due = False

    def _fire(self) -> None:
        local = sniffio.thread_local
        previous, local.name = local.name, self._library
        try:
            handled = self._run()
        finally:
            local.name = previous
        if handled > 1:  # a stream: let more arrive before looking again
            self._schedule_local(self._linger)
        elif self._busy_poll > 0.0:  # request/reply traffic: look again between the loop's
            # other callbacks for a while; other threads need no wake-up meanwhile
            self._poll_until = time.monotonic() + self._busy_poll
            self._soon(self._poll)
        else:  # a single item (request/reply traffic): wake at once for the next one
            self._due = False
            if self._has_work():
                self.wake()

    def _poll(self) -> None:
        if self._has_work():
            self._fire()
        elif time.monotonic() < self._poll_until:
            yield_core()
            self._soon(self._poll)
        else:
            self._due = False
            if self._has_work():  # one arrived between the check and the reset
                self.wake()

    def _linger(self) -> None:
        if self._has_work():
            self._fire()
            return
        self._due = False  # from now on an arrival wakes the loop again
        if self._has_work():  # one arrived between the check and the reset
            self.wake()


class LoopCaller:
    """Runs callables on the loop's thread, from any thread, in arrival order.

    ``busy_poll`` > 0: after a call, the loop keeps looking for the next one for that many
    seconds (between its other callbacks) instead of waiting to be woken, which saves
    request/reply traffic a cross-thread wake-up per message.
    """

    def __init__(self, busy_poll: float = 0.0) -> None:
        self._calls: deque[Callable[[], None]] = deque()
        self._waker = _Waker(self._run, lambda: bool(self._calls), busy_poll)

    def call_soon(self, fn: Callable[[], None]) -> None:
        """Run ``fn()`` on the loop soon (exceptions are logged, never raised)."""
        self._calls.append(fn)
        self._waker.wake()

    def _run(self) -> int:
        calls = self._calls
        handled = 0
        while calls:
            fn = calls.popleft()
            handled += 1
            try:
                fn()
            except Exception:
                _log.exception("a Zenoh event handler failed")
        return handled
