"""The bounded per-subscription queue that enforces a subscription's history QoS.

One :class:`Channel` per subscription, owned by the event loop's thread (transports that call
back on other threads hand items in through a bridge). Items are opaque to the channel. It is
the runtime's implementation of the transport contract's sink (``aiorobo.transport.Sink``:
:meth:`~Channel.offer`, :meth:`~Channel.room`, :meth:`~Channel.count_lost`,
:attr:`~Channel.closed`, :meth:`~Channel.put`).

- KEEP_LAST: :meth:`Channel.offer` never fails; a full queue drops its oldest item (counted).
- KEEP_ALL: :meth:`Channel.offer` on a full queue adds nothing and returns False;
  :meth:`Channel.put` waits for room (backpressure).

There is one write path, :meth:`Channel.offer` (:meth:`~Channel.put` waits for room, then
offers; :meth:`~Channel.push` offers or raises :class:`~aiorobo.WouldBlock`), and one read path,
:meth:`Channel._take` (behind :meth:`~Channel.get_nowait` and :meth:`~Channel.drain`;
:meth:`~Channel.get`, a waiting reader's path, and :class:`SampleReader`, a subscription's
``async for``, take an item themselves, ready or after waiting for it (the two copies of
the common cases; both wait on :meth:`Channel._reader_signal`).
Nothing outside this module touches the channel's fields, except the publisher's inline copy
of :meth:`Channel.offer`'s first branches for its one direct peer (``items``, ``limit``,
``evicting``, ``evicted``); :class:`FanOut`, the in-process transport's zero-copy path, lives
here for that reason.

Waiting uses one one-shot signal per wait (a bare future on asyncio, an anyio event
elsewhere), created only when a side must block, so a busy stream costs a deque operation per
item. Receivers yield to the scheduler (a checkpoint, where a pending cancellation is raised)
even when data is always ready, so that a hot stream never starves other tasks and a
cancelled reader stops at its next item instead of draining its queue: the first item after a
wait goes through a checkpoint, and the number of items between checkpoints adapts to the
reader's pace, doubling up to :data:`CHECKPOINT_EVERY` while a run of items takes under
:data:`CHECKPOINT_INTERVAL` seconds and falling back to one when the reader is slow (a slow
handler, where Ctrl-C must take effect at once). The clock is read once per checkpoint, never
per item. Each wake-up a channel gives (its reader, a producer waiting for room, a fairness
yield) counts in :data:`aiorobo._wakeups.IN_FLIGHT` until its task runs, so that a driver of
virtual time knows when the tasks it woke wait again.

The producer counts only evictions; the consumer counts ``taken`` and keeps the newest taken
item, and ``received`` and ``last`` are derived from those, the queue and ``evicted``.
"""

from __future__ import annotations

import asyncio
import os
import threading
import time
from collections import deque
from collections.abc import Callable, Generator, Iterable
from typing import Any, Generic, TypeVar

import anyio
import anyio.lowlevel

from aiorobo._errors import ClosedError, WouldBlock
from aiorobo._wakeups import IN_FLIGHT, thread_count, yield_counted

__all__ = [
    "CHECKPOINT_EVERY",
    "Channel",
    "FanOut",
    "SampleReader",
    "Signal",
    "fire_signal",
    "new_signal",
    "wait_signal",
]

T = TypeVar("T")

#: A receiver or a publisher that never has to wait yields to the scheduler this often.
CHECKPOINT_EVERY = 256
#: a reader whose run of items between checkpoints took longer than this checkpoints sooner
CHECKPOINT_INTERVAL = 0.005


class _EventSignal:
    """A one-shot wake-up on backends other than asyncio: an ``anyio.Event`` behind the part
    of the ``asyncio.Future`` API the channel uses (``done``, ``set_result``, ``await``)."""

    __slots__ = ("_event", "abandoned")

    def __init__(self) -> None:
        self._event = anyio.Event()
        #: its waiter was cancelled (an asyncio future is then done): a later wake-up is not
        #: counted in flight, since no task takes it
        self.abandoned = False

    def done(self) -> bool:
        return self._event.is_set()

    def set_result(self, result: None) -> None:
        self._event.set()

    def __await__(self) -> Generator[Any, None, None]:
        return self._event.wait().__await__()


#: a one-shot wake-up for one waiting task: a bare future on asyncio (much cheaper than an
#: ``anyio.Event``, and no wrapper to create or call), an :class:`_EventSignal` elsewhere.
#: Cancelling a waiter is safe.
Signal = asyncio.Future[None] | _EventSignal


class _RunningLoop(threading.local):
    """The asyncio loop this thread last ran a signal on (None until then, or after a fork)."""

    loop: asyncio.AbstractEventLoop | None = None


#: ``asyncio.get_running_loop()`` costs a system call (it compares the process id, for forked
#: children), twice per message on a pipeline: the loop is kept per thread instead, and used
#: while it runs (a thread runs one loop at a time, so a running one is the current one)
_RUNNING = _RunningLoop()
os.register_at_fork(after_in_child=lambda: setattr(_RUNNING, "loop", None))


def new_signal() -> Signal:
    """A one-shot wake-up for one task on this thread's running loop (on asyncio a bare
    future of the loop kept per thread, which saves the system call of looking it up)."""
    loop = _RUNNING.loop
    if loop is None or not loop.is_running():
        try:
            loop = _RUNNING.loop = asyncio.get_running_loop()
        except RuntimeError:  # not asyncio (trio)
            return _EventSignal()
    return loop.create_future()


def fire_signal(signal: Signal) -> bool:
    """Wake the waiter of ``signal``, counted in flight until it runs; False if it was
    already woken or its waiter was cancelled (nothing is counted then)."""
    if signal.done():  # a cancelled waiter's future is done
        return False
    signal.set_result(None)
    if type(signal) is _EventSignal and signal.abandoned:
        return False
    IN_FLIGHT.pending += 1
    return True


def _was_fired(signal: Signal) -> bool:
    """True when ``signal`` was woken by :func:`fire_signal` (not cancelled)."""
    if type(signal) is _EventSignal:
        return signal.done()
    return signal.done() and not signal.cancelled()  # type: ignore[union-attr]


async def wait_signal(signal: Signal) -> None:
    """Wait for ``signal`` (its one waiter), taking the wake-up :func:`fire_signal` counted.

    A waiter cancelled before it was woken leaves the signal so that a later
    :func:`fire_signal` counts nothing."""
    try:
        await signal
    finally:
        if _was_fired(signal):
            IN_FLIGHT.pending -= 1
        elif type(signal) is _EventSignal:
            signal.abandoned = True


class Channel(Generic[T]):
    """A bounded FIFO of ``depth`` items with KEEP_LAST or KEEP_ALL semantics."""

    __slots__ = (
        "_budget",
        "_budget_end",
        "_budget_started",
        "_checkpoint_at",
        "_closed",
        "_count",
        "_depth",
        "_keep_all",
        "_last_taken",
        "_reader",
        "_room_waiters",
        "_wakes",
        "evicted",
        "evicting",
        "items",
        "limit",
        "lost",
        "taken",
    )

    def __init__(self, depth: int, *, keep_all: bool = False) -> None:
        self._depth = depth
        self._keep_all = keep_all
        # The producer's fast-path state, public for one reader outside this module: a
        # publisher with this channel as its only, direct peer does offer()'s first two
        # branches inline (aiorobo._publisher: a call costs more than the append). Nothing
        # else outside this module reads or writes them.
        # KEEP_LAST: a bounded deque drops its oldest item by itself on append
        self.items: deque[T] = deque(maxlen=None if keep_all else depth)
        #: how many items offer() may add without looking further: ``depth``; 0 once closed
        #: or while a reader waits, so that the common case needs a single comparison for
        #: "full, closed, or a reader to wake" (the slow path sorts them out)
        self.limit = depth
        #: a full queue takes the item and drops its oldest (open KEEP_LAST, no reader waiting)
        self.evicting = not keep_all
        self._reader: Signal | None = None
        #: reader wake-ups fired whose reader has not run yet (counted in flight meanwhile)
        self._wakes = 0
        #: where they are counted: the count of this thread (the loop's, where channels are
        #: made and read), kept (a per-message look-up of the thread costs more than the rest)
        self._count = thread_count()
        self._room_waiters: deque[Signal] = deque()
        self._closed = False
        #: items a reader takes between checkpoints (adapts to its pace, see the docstring)
        self._budget = 1
        self._budget_started = 0.0
        #: a reader that never waits checkpoints once ``taken`` reaches this (its first item
        #: included, so that a reader in a cancelled scope stops at once)
        self._budget_end = 0
        #: the reader takes items without calling :meth:`get` while ``taken`` is below this:
        #: ``_budget_end``, or 0 while a producer waits for room
        self._checkpoint_at = 0
        self._last_taken: T | None = None
        #: items taken out by the consumer
        self.taken = 0
        #: items pushed out of a full KEEP_LAST queue by newer ones
        self.evicted = 0
        #: items lost before reaching the queue (counted by transports and bridges)
        self.lost = 0

    @property
    def received(self) -> int:
        """Items accepted into the queue (after a KEEP_LAST drop, the new item still counts)."""
        return self.taken + len(self.items) + self.evicted

    @property
    def last(self) -> T | None:
        """The newest item accepted (even if already taken or dropped), None before the first."""
        items = self.items
        return items[-1] if items else self._last_taken

    @property
    def dropped(self) -> int:
        """Items dropped: evicted from a full KEEP_LAST queue, or lost before reaching it."""
        return self.evicted + self.lost

    @property
    def depth(self) -> int:
        """The queue's bound."""
        return self._depth

    @property
    def keep_all(self) -> bool:
        """True when the channel applies backpressure instead of dropping."""
        return self._keep_all

    @property
    def closed(self) -> bool:
        """True once :meth:`close` was called (offers are then accepted and discarded)."""
        return self._closed

    def __len__(self) -> int:
        return len(self.items)

    def room(self) -> int:
        """How many items :meth:`offer` takes now without dropping or refusing one."""
        return self._depth - len(self.items)

    # -- producer side: offer() is the one write path -----------------------------------------

    def offer(self, item: T) -> bool:
        """Add ``item`` without waiting; return False (adding nothing) only when a KEEP_ALL
        queue is full. KEEP_LAST drops its oldest item when full; a closed channel discards
        ``item`` and returns True."""
        items = self.items
        if len(items) < self.limit:
            items.append(item)
            return True
        if self.evicting:  # full, open KEEP_LAST: the append pushes the oldest out
            self.evicted += 1
            items.append(item)
            return True
        reader = self._reader
        if reader is not None:  # the queue is empty: wake the reader, then add
            # wake it (fire_signal, inline: a pipeline's every item comes here)
            self._reader = None
            if not self._closed:
                self.limit = self._depth
                self.evicting = not self._keep_all
            if not reader.done():
                reader.set_result(None)
                if type(reader) is not _EventSignal or not reader.abandoned:
                    self._count.pending += 1
                    self._wakes += 1
            if len(items) < self.limit:
                items.append(item)
                return True
        if self._closed:
            return True
        if self._keep_all:
            return False
        self.evicted += 1  # (a reader was woken on a depth-0 limit) the oldest goes
        items.append(item)
        return True

    def push(self, item: T) -> None:
        """:meth:`offer` ``item``, raising :class:`~aiorobo.WouldBlock` if a KEEP_ALL queue
        is full."""
        if not self.offer(item):
            raise WouldBlock(
                f"the KEEP_ALL queue (depth {self._depth}) of a subscription is full; "
                "use `await publish()` to wait for room"
            )

    async def put(self, item: T) -> None:
        """Add ``item``, waiting for room under KEEP_ALL (a closed channel discards it)."""
        while not self.offer(item):
            event = new_signal()
            self._room_waiters.append(event)
            self._checkpoint_at = 0  # the reader's next take goes through get(), which wakes us
            try:
                await wait_signal(event)
            except BaseException:
                if event in self._room_waiters:
                    self._room_waiters.remove(event)
                elif self._room_waiters:
                    # we were woken but leave: hand the wake-up on to the next waiter
                    fire_signal(self._room_waiters.popleft())
                self._waiters_changed()
                raise

    def count_lost(self, n: int = 1) -> None:
        """Count items lost before reaching the queue (bridges, gaps in sequence numbers)."""
        self.lost += n

    # -- consumer side: _take() is the one read path ------------------------------------------

    def _take(self) -> T:
        """Take the oldest item (there is one) and wake a producer waiting for room."""
        self.taken += 1
        item = self._last_taken = self.items.popleft()
        if self._room_waiters:
            fire_signal(self._room_waiters.popleft())
            self._waiters_changed()
        return item

    def _renew_budget(self) -> None:
        """The items until the next checkpoint: twice as many after a quick run (up to
        :data:`CHECKPOINT_EVERY`), one after a slow one."""
        now = time.perf_counter()
        if now - self._budget_started < CHECKPOINT_INTERVAL:
            self._budget = min(self._budget * 2, CHECKPOINT_EVERY)
        else:
            self._budget = 1
        self._budget_started = now
        self._budget_end = self.taken + self._budget

    def get_nowait(self) -> T:
        """Take the oldest item; raise :class:`~aiorobo.WouldBlock` when empty (ClosedError
        once closed and drained)."""
        if not self.items:
            if self._closed:
                raise ClosedError("the subscription is closed")
            raise WouldBlock("no item is waiting")
        return self._take()

    def _waiters_changed(self) -> None:
        """Let a SampleReader take items itself again once no producer waits for room."""
        self._checkpoint_at = 0 if self._room_waiters else self._budget_end

    def _reader_signal(self) -> Signal:
        """The signal a reader of the empty channel waits on (offers take their slow path,
        which fires it, meanwhile); ClosedError once closed (and drained)."""
        if self._closed:
            raise ClosedError("the subscription is closed")
        signal = self._reader
        if signal is None or signal.done():  # done: an asyncio waiter's, cancelled
            loop = _RUNNING.loop  # new_signal(), inline
            if loop is not None and loop.is_running():
                signal = self._reader = loop.create_future()
            else:
                signal = self._reader = new_signal()
            self.limit = 0
            self.evicting = False
        elif type(signal) is _EventSignal:
            signal.abandoned = False  # (a cancelled waiter's) event waited on again
        return signal

    def _reader_cancelled(self, signal: Signal) -> None:
        """The reader waiting on ``signal`` was cancelled: a wake-up it was given is taken
        back, and a later one counts nothing."""
        if self._wakes and _was_fired(signal):  # woken, then cancelled
            self._wakes -= 1
            self._count.pending -= 1
        elif type(signal) is _EventSignal and not signal.done():
            signal.abandoned = True  # cancelled (an asyncio future is then done)

    async def get(self) -> T:
        """Take the oldest item, waiting for one; ClosedError once closed and drained."""
        items = self.items
        if not items:
            while not items:
                signal = self._reader_signal()
                try:
                    await signal
                except BaseException:
                    self._reader_cancelled(signal)
                    raise
                if self._wakes:  # woken by an offer or close: this task took the wake-up
                    self._wakes -= 1
                    self._count.pending -= 1
            # we suspended: the fairness budget starts again
            self._budget_end = self.taken + self._budget
            self._budget_started = time.perf_counter()
        elif self.taken >= self._budget_end:
            self._renew_budget()
            await yield_counted()
            if not items:
                return await self.get()
        # _take() and _waiters_changed(), inline (a pipeline's reader comes here per item)
        self.taken += 1
        item = self._last_taken = items.popleft()
        if self._room_waiters:
            fire_signal(self._room_waiters.popleft())
        self._checkpoint_at = 0 if self._room_waiters else self._budget_end
        return item

    def drain(self) -> list[T]:
        """Take every queued item at once."""
        taken = []
        while self.items:
            taken.append(self._take())
        while self._room_waiters:
            fire_signal(self._room_waiters.popleft())
        self._waiters_changed()
        return taken

    def close(self) -> None:
        """Stop accepting items; wake every waiter (readers get ClosedError once drained)."""
        self._closed = True
        self.limit = 0
        self.evicting = False
        reader, self._reader = self._reader, None
        if reader is not None and not reader.done():  # wake it, counted as an offer counts
            reader.set_result(None)
            if type(reader) is not _EventSignal or not reader.abandoned:
                self._count.pending += 1
                self._wakes += 1
        while self._room_waiters:
            fire_signal(self._room_waiters.popleft())
        self._waiters_changed()


class SampleReader:
    """A subscription's hot read path: an async iterator over the payloads of a channel of
    transport samples, ``(payload, source_timestamp_ns, sequence_number, origin)``.

    It takes a ready item itself (no call per message), waits for one itself as
    :meth:`Channel.get` does (no coroutine in between), and checkpoints in
    :meth:`Channel.get`; a closed and drained channel ends the iteration. A sample whose
    ``origin.lifespan_ns`` is set is first given to ``expired(sample)``, and skipped when that
    says it is stale.
    """

    __slots__ = ("_channel", "_expired")

    def __init__(self, channel: Channel[Any], expired: Callable[[Any], bool]) -> None:
        self._channel = channel
        self._expired = expired

    def __aiter__(self) -> SampleReader:
        return self

    async def __anext__(self) -> Any:
        channel = self._channel
        items = channel.items
        taken = channel.taken
        if items and taken < channel._checkpoint_at:
            # Channel._take() without its waiter check: ``_checkpoint_at`` is 0 while a
            # producer waits for room, so none waits here
            channel.taken = taken + 1
            sample = channel._last_taken = items.popleft()
        elif items:  # a checkpoint due, or a producer waiting for room
            try:
                sample = await channel.get()
            except ClosedError:
                raise StopAsyncIteration from None
        else:  # empty: Channel.get()'s wait, here (a pipeline's stage waits once per item:
            # a coroutine less per message)
            while not items:
                try:
                    signal = channel._reader_signal()
                except ClosedError:
                    raise StopAsyncIteration from None
                try:
                    await signal
                except BaseException:
                    channel._reader_cancelled(signal)
                    raise
                if channel._wakes:  # woken by an offer or close: this task took the wake-up
                    channel._wakes -= 1
                    channel._count.pending -= 1
            # as in Channel.get(): the fairness budget starts again, and the item is taken
            channel._budget_end = channel.taken + channel._budget
            channel._budget_started = time.perf_counter()
            channel.taken += 1
            sample = channel._last_taken = items.popleft()
            if channel._room_waiters:
                fire_signal(channel._room_waiters.popleft())
            channel._checkpoint_at = 0 if channel._room_waiters else channel._budget_end
        if sample[3].lifespan_ns and self._expired(sample):
            return await self.__anext__()
        return sample[0]


class FanOut:
    """The zero-copy path: one shared item offered to a fixed tuple of sinks, in order.

    For a :class:`Channel` with room, or a full KEEP_LAST one, :meth:`offer` does
    :meth:`Channel.offer`'s first branches without the call (a call costs more than the
    append); every other case goes through the sink's ``offer``. Built once per change of the
    sinks (a match or unmatch), so that the type of each sink is looked at then, not per item.
    """

    __slots__ = ("_channels", "_keep_all", "_sinks")

    def __init__(self, sinks: Iterable[Any], keep_all: Iterable[Any] = ()) -> None:
        self._sinks = tuple(sinks)
        #: the KEEP_ALL sinks among them, whose room :meth:`offer_if_room` checks
        self._keep_all = tuple(keep_all)
        #: True when every sink is a Channel (the common case: no type check per item)
        self._channels = all(type(s) is Channel for s in (*self._sinks, *self._keep_all))

    def offer(self, item: Any) -> None:
        """Offer ``item`` to every sink (full KEEP_ALL sinks refuse it: check first)."""
        if self._channels:
            for sink in self._sinks:
                items = sink.items
                if len(items) < sink.limit:
                    items.append(item)
                elif sink.evicting:  # full, open KEEP_LAST: the append pushes the oldest out
                    sink.evicted += 1
                    items.append(item)
                else:
                    sink.offer(item)
            return
        for sink in self._sinks:
            sink.offer(item)

    def full(self) -> bool:
        """True when one of the KEEP_ALL sinks is full (and open)."""
        if self._channels:
            for sink in self._keep_all:
                if len(sink.items) >= sink._depth and not sink._closed:
                    return True
            return False
        return any(sink.room() <= 0 and not sink.closed for sink in self._keep_all)

    def offer_if_room(self, item: Any) -> bool:
        """:meth:`offer` ``item`` and return True, unless a KEEP_ALL sink is full: then offer
        nothing and return False."""
        if self._channels:  # full(), inline: this runs once per publish
            for sink in self._keep_all:
                if len(sink.items) >= sink._depth and not sink._closed:
                    return False
        elif self.full():
            return False
        self.offer(item)
        return True
