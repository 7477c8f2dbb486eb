"""The bounded per-subscription queue that enforces a subscription's history QoS.

One :class:`Channel` per subscription, owned by the event loop's thread (transports that call
back on other threads hand items in through a bridge). Items are opaque to the channel.

- KEEP_LAST: :meth:`Channel.push` never waits; a full queue drops its oldest item (counted).
- KEEP_ALL: :meth:`Channel.put` waits for room (backpressure); :meth:`Channel.push` on a full
  queue raises :class:`~aiorobo.WouldBlock`.

Waiting uses one one-shot signal per wait (a bare future on asyncio, an anyio event
elsewhere), created only when a side must block, so a busy stream costs a deque operation per
item. Receivers yield to the scheduler (a checkpoint, where a pending cancellation is raised)
even when data is always ready, so that a hot stream never starves other tasks and a
cancelled reader stops at its next item instead of draining its queue: the first item after a
wait goes through a checkpoint, and the number of items between checkpoints adapts to the
reader's pace, doubling up to :data:`CHECKPOINT_EVERY` while a run of items takes under
:data:`CHECKPOINT_INTERVAL` seconds and falling back to one when the reader is slow (a slow
handler, where Ctrl-C must take effect at once). The clock is read once per checkpoint, never
per item.

The producer counts only evictions; the consumer counts ``taken`` and keeps the newest taken
item, and ``received`` and ``last`` are derived from those, the queue and ``evicted``.

Hot paths inline parts of this class to save a Python call per message (a call costs more than
the whole body here); keep them in step when changing the fields they touch:

- the ready path of :meth:`Channel.get` in ``Subscription.__anext__`` (aiorobo._subscription):
  ``_items``, ``taken``, ``_checkpoint_at``, ``_last_taken`` (a producer waiting for room sets
  ``_checkpoint_at`` to 0, so that the reader's next item goes through :meth:`Channel.get`,
  which wakes it);
- :meth:`Channel.push` up to its slow path (``len(_items) >= _limit`` and not ``_evicting``)
  in ``Publisher.publish`` (aiorobo._publisher) and in the memory transport's fan-out
  (aiorobo.transport.memory): ``_items``, ``_limit``, ``_evicting``, ``evicted``.
"""

from __future__ import annotations

import asyncio
import time
from collections import deque
from collections.abc import Callable, Generator
from typing import Any, Generic, TypeVar

import anyio
import anyio.lowlevel

from aiorobo._errors import ClosedError, WouldBlock

__all__ = ["CHECKPOINT_EVERY", "Channel", "DirectLink"]

T = TypeVar("T")

#: A receiver or a publisher that never has to wait yields to the scheduler this often.
CHECKPOINT_EVERY = 256
#: a reader whose run of items between checkpoints took longer than this checkpoints sooner
CHECKPOINT_INTERVAL = 0.005


class _EventSignal:
    """A one-shot wake-up on backends other than asyncio: an ``anyio.Event`` behind the part
    of the ``asyncio.Future`` API the channel uses (``done``, ``set_result``, ``await``)."""

    __slots__ = ("_event",)

    def __init__(self) -> None:
        self._event = anyio.Event()

    def done(self) -> bool:
        return self._event.is_set()

    def set_result(self, result: None) -> None:
        self._event.set()

    def __await__(self) -> Generator[Any, None, None]:
        return self._event.wait().__await__()


#: a one-shot wake-up: a bare future on asyncio (much cheaper than an ``anyio.Event``, and no
#: wrapper to create or call), an :class:`_EventSignal` elsewhere. Cancelling a waiter is safe.
_Signal = asyncio.Future[None] | _EventSignal


def _new_signal() -> _Signal:
    try:
        loop = asyncio.get_running_loop()
    except RuntimeError:  # not asyncio (trio)
        return _EventSignal()
    return loop.create_future()


def _fire(signal: _Signal) -> None:
    if not signal.done():  # a cancelled waiter's future is done
        signal.set_result(None)


class Channel(Generic[T]):
    """A bounded FIFO of ``depth`` items with KEEP_LAST or KEEP_ALL semantics."""

    __slots__ = (
        "_budget",
        "_budget_end",
        "_budget_started",
        "_checkpoint_at",
        "_closed",
        "_depth",
        "_evicting",
        "_items",
        "_keep_all",
        "_last_taken",
        "_limit",
        "_reader",
        "_room_waiters",
        "evicted",
        "lost",
        "taken",
    )

    def __init__(self, depth: int, *, keep_all: bool = False) -> None:
        self._depth = depth
        self._keep_all = keep_all
        # KEEP_LAST: a bounded deque drops its oldest item by itself on append
        self._items: deque[T] = deque(maxlen=None if keep_all else depth)
        #: how many items a producer may add without looking further: ``depth``; 0 once closed
        #: or while a reader waits, so that the producers' hot paths need a single comparison
        #: for "full, closed, or a reader to wake" (the slow path sorts them out)
        self._limit = depth
        #: a full queue takes the item and drops its oldest (open KEEP_LAST, no reader waiting)
        self._evicting = not keep_all
        self._reader: _Signal | None = None
        self._room_waiters: deque[_Signal] = deque()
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
        return self.taken + len(self._items) + self.evicted

    @property
    def last(self) -> T | None:
        """The newest item accepted (even if already taken or dropped), None before the first."""
        items = self._items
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
        """True once :meth:`close` was called."""
        return self._closed

    def __len__(self) -> int:
        return len(self._items)

    def has_room(self) -> bool:
        """True when :meth:`push` would neither drop nor fail."""
        return len(self._items) < self._depth

    # -- producer side ------------------------------------------------------------------------

    def push(self, item: T) -> None:
        """Add ``item`` without waiting (KEEP_LAST drops the oldest when full)."""
        items = self._items
        if len(items) >= self._limit:
            if self._reader is not None:  # the queue is empty: wake the reader, then add
                self._wake_reader()  # (which gives _limit back unless closed)
                if len(items) < self._limit:
                    items.append(item)
                    return
            if self._closed:
                return
            if self._keep_all:
                raise WouldBlock(
                    f"the KEEP_ALL queue (depth {self._depth}) of a subscription is full; "
                    "use `await publish()` to wait for room"
                )
            self.evicted += 1  # the append below pushes the oldest out
        items.append(item)

    def offer(self, item: T) -> bool:
        """Add ``item`` if there is room (or under KEEP_LAST); return False if KEEP_ALL is full."""
        items = self._items
        if len(items) >= self._limit:
            if self._reader is not None:  # the queue is empty: wake the reader, then add
                self._wake_reader()  # (which gives _limit back unless closed)
                if len(items) < self._limit:
                    items.append(item)
                    return True
            if self._closed:
                return True
            if self._keep_all:
                return False
            self.evicted += 1  # the append below pushes the oldest out
        items.append(item)
        return True

    def _wait_for_items(self) -> _Signal:
        """The reader's signal; producers take their slow path (which sets it) meanwhile."""
        event = self._reader
        if event is None:
            event = self._reader = _new_signal()
            self._limit = 0
            self._evicting = False
        return event

    def _wake_reader(self) -> None:
        reader = self._reader
        if reader is not None:
            self._reader = None
            if not self._closed:
                self._limit = self._depth
                self._evicting = not self._keep_all
            _fire(reader)

    async def put(self, item: T) -> None:
        """Add ``item``, waiting for room under KEEP_ALL (a closed channel discards it)."""
        while self._keep_all and len(self._items) >= self._depth and not self._closed:
            event = _new_signal()
            self._room_waiters.append(event)
            self._checkpoint_at = 0  # the reader's next take goes through get(), which wakes us
            try:
                await event
            except BaseException:
                if event in self._room_waiters:
                    self._room_waiters.remove(event)
                elif self._room_waiters:
                    # we were woken but leave: hand the wake-up on to the next waiter
                    _fire(self._room_waiters.popleft())
                self._waiters_changed()
                raise
        if self._closed:
            return
        self.push(item)

    def count_drop(self, n: int = 1) -> None:
        """Count items lost before reaching the queue (bridges, gaps in sequence numbers)."""
        self.lost += n

    # -- consumer side ------------------------------------------------------------------------

    def get_nowait(self) -> T:
        """Take the oldest item; raise :class:`~aiorobo.WouldBlock` when empty (ClosedError if
        closed)."""
        items = self._items
        if not items:
            if self._closed:
                raise ClosedError("the subscription is closed")
            raise WouldBlock("nothing is waiting in the queue")
        self.taken += 1
        item = self._last_taken = items.popleft()
        if self._room_waiters:
            _fire(self._room_waiters.popleft())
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

    def _waiters_changed(self) -> None:
        """Let the reader's ready path run again once no producer waits for room."""
        self._checkpoint_at = 0 if self._room_waiters else self._budget_end

    async def get(self) -> T:
        """Take the oldest item, waiting for one; ClosedError once closed and drained."""
        items = self._items
        if not items:
            while not items:
                if self._closed:
                    raise ClosedError("the subscription is closed")
                await self._wait_for_items()
            # we suspended: the fairness budget starts again
            self._budget_end = self.taken + self._budget
            self._budget_started = time.perf_counter()
        elif self.taken >= self._budget_end:
            self._renew_budget()
            await anyio.lowlevel.checkpoint()
            if not items:
                return await self.get()
        self.taken += 1
        item = self._last_taken = items.popleft()
        if self._room_waiters:
            _fire(self._room_waiters.popleft())
        self._waiters_changed()
        return item

    def drain(self) -> list[T]:
        """Take every queued item at once."""
        taken = list(self._items)
        if taken:
            self.taken += len(taken)
            self._last_taken = taken[-1]
        self._items.clear()
        while self._room_waiters:
            _fire(self._room_waiters.popleft())
        self._waiters_changed()
        return taken

    def close(self) -> None:
        """Stop accepting items; wake every waiter (readers get ClosedError once drained)."""
        self._closed = True
        self._limit = 0
        self._evicting = False
        self._wake_reader()
        while self._room_waiters:
            _fire(self._room_waiters.popleft())
        self._waiters_changed()


class DirectLink:
    """A publisher link that can hand samples unchanged to its only peer's channel.

    An in-process transport sets :attr:`direct_channel` to that channel (None when samples
    need the link: no peer or several, serialization, history, raw peers) and calls
    :attr:`on_direct_change` whenever it changes, so that ``Publisher.publish`` can fill the
    channel without a call.
    """

    direct_channel: Channel[Any] | None = None
    on_direct_change: Callable[[], None] | None = None

    def _set_direct(self, channel: Channel[Any] | None) -> None:
        self.direct_channel = channel
        if self.on_direct_change is not None:
            self.on_direct_change()
