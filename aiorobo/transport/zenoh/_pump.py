"""Pulling samples from a Zenoh ring or FIFO channel onto the event loop, without a callback.

A Python callback costs Zenoh a Python thread state and a GIL hand-over for every sample; a
ring channel (``zenoh.handlers.RingChannel``) receives in Rust, without the GIL, and drops its
oldest sample when full, which is exactly KEEP_LAST (a FIFO channel, for KEEP_ALL, makes Zenoh
wait instead). A :class:`HandlerPump` gives the handler one
waiter thread that blocks in ``recv()`` (GIL released) while the handler is empty. When a
sample arrives the waiter hands it to the loop and waits; the loop takes that sample and all
that queued up behind it with ``try_recv()``, keeps looking for :data:`LINGER` seconds while a
stream goes on, and lets the waiter block again once the handler stays empty. Only one side
takes from the handler at a time, so samples keep their order, and a steady stream costs one
cross-thread wake-up per batch instead of one per sample.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Any

import sniffio

from aiorobo.transport._cores import yield_core
from aiorobo.transport.zenoh._bridge import loop_scheduler

__all__ = ["BUDGET", "BYTES_BUDGET", "RETRY", "RETRY_MAX", "SLOW_READER", "HandlerPump"]

_log = logging.getLogger("aiorobo.transport.zenoh")

#: the most samples one loop turn takes before letting other tasks run
BUDGET = 512
#: the most payload bytes one loop turn takes (as ``deliver`` reports them): large samples are
#: then read while the ones before them are still in the cache, and their buffers, freed by
#: the reader in between, are reused instead of growing the heap (a page fault per 4 KiB)
BYTES_BUDGET = 4 * 1024 * 1024
#: how often (s) a pump whose channel is full looks for room again
RETRY = 0.001
#: the longest it waits between two looks while the channel stays full
RETRY_MAX = 0.05
#: a KEEP_LAST reader that let this many seconds pass after a pump turn is slow: the
#: pump then brings it the newest samples (its queue drops its oldest) instead of the oldest
SLOW_READER = 0.005


class HandlerPump:
    """Moves samples from ``handler`` (a Zenoh ring or FIFO handler) to ``deliver`` on the loop.

    ``deliver(sample)`` runs on the loop's thread for every sample, in arrival order; it must
    not raise (an exception is logged and the sample lost), and may return the sample's size in
    bytes, which counts towards the turn's :data:`BYTES_BUDGET`. ``room()``, if given, says how
    many samples may be delivered now (KEEP_ALL: the room left in the channel); while it is 0
    the pump leaves the rest in the handler and looks again after :data:`RETRY` seconds (backing
    off to :data:`RETRY_MAX`), so a FIFO handler fills and Zenoh pushes back on the publisher.
    If there is still no room after ``wait`` seconds the pump takes what queued and counts it
    with ``drop(n)`` (a stalled reader must not stall the whole session), and goes on doing so
    until room appears. ``keep_last``: ``room()`` only bounds a turn while the reader keeps up
    (it made room since the last turn, which ended less than ``slow_reader`` seconds ago), so
    that what the reader would not get to before newer samples push it out is left in Zenoh's
    ring, which drops its oldest in Rust, unchecked and undecoded (the losses show as sequence
    gaps); a reader that made no room since the last turn, or for longer than that, gets a whole
    batch, and its queue keeps the newest.
    ``busy_poll`` > 0: after a sample the loop itself keeps polling the handler (between its
    other callbacks) for that many seconds before it parks on the waiter again, which saves
    request/reply traffic two thread wake-ups per sample at the cost of a busy core meanwhile.
    Create the pump on the loop that should receive; :meth:`close` it there. Undeclaring the
    Zenoh subscriber also ends the waiter thread (its ``recv()`` then fails).
    """

    def __init__(
        self,
        handler: Any,
        deliver: Callable[[Any], int | None],
        *,
        name: str,
        room: Callable[[], int] | None = None,
        drop: Callable[[int], None] | None = None,
        wait: float = 1.0,
        busy_poll: float = 0.0,
        keep_last: bool = False,
        slow_reader: float = SLOW_READER,
    ) -> None:
        self._recv = handler.recv
        self._try_recv = handler.try_recv
        self._deliver = deliver
        self._room = room
        self._drop = drop
        self._wait_limit = wait
        self._keep_last = keep_last
        self._slow_reader = slow_reader
        self._last_turn = 0.0
        self._busy_poll = busy_poll
        self._poll_until = 0.0
        self._full_since: float | None = None
        schedulers = loop_scheduler()
        self._schedule, self._soon = schedulers.threadsafe, schedulers.soon
        self._schedule_later = schedulers.later
        self._library = sniffio.current_async_library()
        self._first: Any = None
        self._retry = False  # the waiter sleeps, then wakes the loop, instead of receiving
        self._retry_delay = RETRY
        self._resume = threading.Event()
        self._closed = False
        self._thread = threading.Thread(target=self._wait, name=name, daemon=True)
        self._thread.start()

    @property
    def alive(self) -> bool:
        """True while the waiter thread runs (for tests)."""
        return self._thread.is_alive()

    def close(self) -> None:
        """Stop delivering; the waiter thread ends at its next wake-up."""
        self._closed = True
        self._resume.set()

    # -- on the waiter thread ----------------------------------------------------------------

    def _wait(self) -> None:
        recv, resume = self._recv, self._resume
        while not self._closed:
            if self._retry:
                time.sleep(self._retry_delay)
                self._retry_delay = min(2 * self._retry_delay, RETRY_MAX)
            else:
                try:
                    self._first = recv()
                except Exception:  # the subscriber was undeclared: the handler is closed
                    return
            resume.clear()
            try:
                self._schedule(self._fire)
            except RuntimeError:  # the loop is closed
                return
            resume.wait()

    # -- on the loop -------------------------------------------------------------------------

    def _fire(self) -> None:
        local = sniffio.thread_local
        previous, local.name = local.name, self._library
        try:
            room = self._room
            if room is None:
                limit = BUDGET
            elif self._keep_last:
                limit = self._keep_last_limit(room())
            else:
                limit = min(BUDGET, room())
            taken = self._take(limit) if limit > 0 else self._full()
        finally:
            local.name = previous
        if self._keep_last:  # the reader's time starts now
            self._last_turn = time.monotonic()
        if limit <= 0:  # no room: the waiter looks again after RETRY
            self._retry = True
            self._resume.set()
        elif taken >= limit:  # more may be queued: come back after the other ready tasks
            self._schedule(self._fire)
        elif taken > 1:  # a stream: let more arrive before looking again
            self._schedule_later(self._linger)
        elif self._busy_poll > 0.0:  # keep looking for a while, the waiter stays parked
            self._poll_until = time.monotonic() + self._busy_poll
            self._soon(self._poll)
        else:  # a single sample (request/reply traffic): block for the next one, but only
            # once the tasks it woke have run (waking the waiter now makes it fight them for
            # the GIL on the way to their reply)
            self._retry = False
            self._soon(self._resume.set)

    def _keep_last_limit(self, room: int) -> int:
        """How many samples a KEEP_LAST turn takes: no more than the queue has room for while
        the reader keeps up; a batch when it made no room since the last turn (it is busy, or
        does not read: the newest must be there when it looks) or that turn is more than
        ``slow_reader`` seconds ago."""
        if room <= 0 or time.monotonic() - self._last_turn > self._slow_reader:
            return BUDGET
        return min(BUDGET, room)

    def _poll(self) -> None:
        """Busy polling: look again after the other ready callbacks, until ``busy_poll``
        seconds passed without a sample; then park on the waiter again."""
        if self._closed:
            return
        if self._peek():
            self._fire()
        elif time.monotonic() < self._poll_until:
            yield_core()
            self._soon(self._poll)
        else:
            self._retry = False
            self._resume.set()

    def _linger(self) -> None:
        if self._closed:
            return
        if self._peek():
            self._fire()
        else:
            self._retry = False
            self._resume.set()

    def _peek(self) -> bool:
        """Take one sample into ``_first`` if the handler has one."""
        try:
            sample = self._try_recv()
        except Exception:  # closed meanwhile
            return False
        if sample is None:
            return False
        self._first = sample
        return True

    def _full(self) -> int:
        """No room: after ``wait`` seconds of that, take and drop what queued."""
        now = time.monotonic()
        if self._full_since is None:
            self._full_since = now
            return 0
        if now - self._full_since < self._wait_limit or self._closed:
            return 0
        dropped = 0 if self._first is None else 1
        self._first = None
        try:
            while dropped < BUDGET and self._try_recv() is not None:
                dropped += 1
        except Exception:  # closed meanwhile
            pass
        if dropped and self._drop is not None:
            self._drop(dropped)
        return dropped

    def _take(self, limit: int) -> int:
        """Deliver the waiting sample and whatever else is queued (up to ``limit`` samples,
        or until :data:`BYTES_BUDGET` is reached, which counts as ``limit``)."""
        self._full_since = None
        self._retry_delay = RETRY
        first, self._first = self._first, None
        if self._closed:
            return 0
        deliver, try_recv = self._deliver, self._try_recv
        taken = size = 0
        try:
            if first is not None:
                taken = 1
                size = deliver(first) or 0
            while taken < limit:
                if size >= BYTES_BUDGET:  # as if the limit was reached: more may be queued
                    return limit
                sample = try_recv()
                if sample is None:
                    break
                taken += 1
                size += deliver(sample) or 0
        except Exception:
            if not self._closed:
                _log.exception("delivering a Zenoh sample failed")
        return taken
