"""Handing work from Zenoh's threads to the event loop, in batches.

Zenoh calls back on its own threads, which must never touch a :class:`~aiorobo._channel.Channel`
or any other loop-owned object. Each bridge keeps a thread-safe deque and asks the loop for ONE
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
from typing import Any, NamedTuple

import sniffio

from aiorobo._channel import Channel
from aiorobo.transport.zenoh._polling import yield_core

__all__ = ["LoopCaller", "LoopSchedulers", "SampleInbox", "loop_scheduler"]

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


class SampleInbox:
    """Samples from Zenoh threads on their way into one subscription's channel.

    Other threads only queue what they receive (:meth:`offer`); the loop turns a whole batch
    into channel items at once with ``accept`` (``None`` for an item to drop, which ``accept``
    counts itself), so the per-sample work and the GIL stay on one thread.
    KEEP_LAST: at most ``depth`` samples wait; beyond that the oldest is dropped and counted.
    KEEP_ALL: a thread waits up to ``wait`` seconds for room (queue plus channel below
    ``depth``), then drops the sample and counts it; while it finds no room after such a
    timeout it drops at once (so a stalled loop costs one ``wait``, not one per sample). It
    never waits on the loop's own thread.
    """

    def __init__(
        self,
        channel: Channel[Any],
        *,
        wait: float = 1.0,
        accept: Callable[[Any], Any] | None = None,
    ) -> None:
        self.channel = channel
        self.depth = channel.depth
        self.keep_all = channel.keep_all
        self.wait = wait
        self._accept = accept
        self._pending: deque[Any] = deque()
        self._lock = threading.Lock()
        self._lost = 0
        self._stalled = False
        self._waker = _Waker(self._drain, lambda: bool(self._pending or self._lost))

    def count_lost(self, n: int = 1) -> None:
        """Count samples lost before the queue (malformed, dropped); added to the channel's
        ``dropped`` at the next drain."""
        self._lost += n
        self._waker.wake()

    def offer(self, sample: Any) -> None:
        """Queue ``sample`` from any thread."""
        ident = threading.get_ident()
        pending = self._pending
        if self.keep_all:
            self._offer_waiting(sample)
            return
        if len(pending) >= self.depth:
            try:
                pending.popleft()
                self._lost += 1
            except IndexError:
                pass
        pending.append(sample)
        if ident == self._waker.loop_thread:
            self._drain()
        else:
            self._waker.wake()

    def _offer_waiting(self, sample: Any) -> None:
        pending, channel = self._pending, self.channel
        on_loop = threading.get_ident() == self._waker.loop_thread
        deadline = None
        while True:
            with self._lock:
                if len(pending) + len(channel) < self.depth or channel.closed:
                    pending.append(sample)
                    self._stalled = False
                    break
            if on_loop or self._stalled:
                self._lost += 1
                self._waker.wake()
                return
            now = time.monotonic()
            if deadline is None:
                deadline = now + self.wait
                self._waker.wake()
            elif now >= deadline:
                self._lost += 1
                self._stalled = True
                self._waker.wake()
                return
            time.sleep(0.0005)
        if on_loop:
            self._drain()
        else:
            self._waker.wake()

    def _drain(self) -> int:
        channel, pending, accept = self.channel, self._pending, self._accept
        handled = len(pending)
        if self._lost:
            lost, self._lost = self._lost, 0
            channel.count_drop(lost)
        if channel.closed:
            pending.clear()
            return handled
        if self.keep_all:
            with self._lock:
                while pending:
                    item = pending[0] if accept is None else accept(pending[0])
                    if item is not None and not channel.offer(item):
                        break  # cannot happen while offers respect the bound
                    pending.popleft()
            return handled
        push, pop = channel.push, pending.popleft
        if accept is None:
            while pending:
                push(pop())
            return handled
        while pending:
            item = accept(pop())
            if item is not None:
                push(item)
        return handled
