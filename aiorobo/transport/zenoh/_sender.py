"""Putting a KEEP_ALL publisher's samples from one thread of its own, in order.

A RELIABLE KEEP_ALL publisher uses Zenoh's BLOCK congestion control, so a ``put`` may wait for
the network (or a slow subscriber) and must not run on the event loop. The loop serializes each
message (so an encoding error still raises in ``publish()``) and appends ``(payload,
attachment)`` to a bounded deque; a :class:`PutSender` thread takes them out and puts them, one
after the other. The loop wakes the thread only when it is idle (the deque went from empty to
non-empty), so a burst costs no thread hand-over per message and Zenoh batches as it would for
a native program. A BLOCK put releases the GIL while it waits, so the loop keeps running.

When the deque is full (by count or by bytes) the publisher waits in :meth:`wait_for_room` until
the thread has brought it back to half: KEEP_ALL backpressure reaches the publisher as it does
on the memory transport. :meth:`close` lets the thread put what is queued, then undeclare the
Zenoh publisher; :meth:`flush` waits (bounded) for that.
"""

from __future__ import annotations

import contextlib
import logging
import threading
from collections import deque
from collections.abc import Callable
from typing import Any

import anyio

from aiorobo.transport.zenoh._bridge import loop_scheduler

__all__ = ["MAX_QUEUED_BYTES", "PutSender"]

_log = logging.getLogger("aiorobo.transport.zenoh")

#: the most payload bytes one publisher keeps queued (at least one sample is always accepted)
MAX_QUEUED_BYTES = 16 * 1024 * 1024


class PutSender:
    """One BLOCK publisher's sender thread and its bounded queue.

    ``put(payload, attachment=...)`` is the Zenoh publisher's put; ``finish()`` runs on the
    thread once the queue is empty after :meth:`close` (it undeclares the publisher). The
    thread starts with the first sample. Create it on the loop that publishes.
    """

    def __init__(
        self,
        put: Callable[..., Any],
        finish: Callable[[], None],
        *,
        max_count: int,
        name: str,
        max_bytes: int = MAX_QUEUED_BYTES,
    ) -> None:
        self._put = put
        self._finish = finish
        self._name = name
        self.max_count = max(1, max_count)
        self.max_bytes = max(1, max_bytes)
        self._half_count = self.max_count // 2
        self._half_bytes = self.max_bytes // 2
        self._items: deque[tuple[bytes, bytes]] = deque()
        self._in_bytes = 0  # written on the loop only
        self._out_bytes = 0  # written on the thread only
        self._idle = True  # the thread waits (or has not started): wake it on the next sample
        self._wake = threading.Event()
        self._thread: threading.Thread | None = None
        self._closing = False
        self._finished = threading.Event()
        self._want_room = False  # the loop waits for the queue to come back to half
        self._room: anyio.Event | None = None
        self._schedule = loop_scheduler().threadsafe
        self._failed = False

    # -- on the loop -------------------------------------------------------------------------

    @property
    def closing(self) -> bool:
        """True once :meth:`close` was called."""
        return self._closing

    @property
    def finished(self) -> bool:
        """True once the queue is put and ``finish`` ran."""
        return self._finished.is_set()

    @property
    def queued(self) -> int:
        """Samples accepted and not yet handed to Zenoh."""
        return len(self._items)

    def offer(self, payload: bytes, attachment: bytes) -> bool:
        """Queue one sample; False (nothing queued) when the queue is full."""
        items = self._items
        if (
            items
            and (len(items) >= self.max_count or self._in_bytes - self._out_bytes >= self.max_bytes)
        ) or self._closing:
            return False
        items.append((payload, attachment))
        self._in_bytes += len(payload)
        if self._idle:
            self._idle = False
            self._start_or_wake()
        return True

    def _start_or_wake(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name=self._name, daemon=True)
            self._thread.start()
        else:
            self._wake.set()

    def _full(self) -> bool:
        items = self._items
        return bool(items) and (
            len(items) >= self.max_count or self._in_bytes - self._out_bytes >= self.max_bytes
        )

    async def wait_for_room(self) -> None:
        """Wait until the thread has brought a full queue back to half."""
        while self._full() and not self._closing:
            room = self._room
            if room is None:
                room = self._room = anyio.Event()
            self._want_room = True  # set before looking again: the thread may just have emptied
            if not self._full():
                break
            await room.wait()

    def _room_made(self) -> None:
        room, self._room = self._room, None
        if room is not None:
            room.set()

    def close(self) -> None:
        """Put what is queued, then run ``finish`` (on the thread; at once if it never ran)."""
        if self._closing:
            return
        self._closing = True
        self._room_made()
        if self._thread is None:
            self._finished.set()
            self._finish()
        else:
            self._wake.set()

    def flush(self, timeout: float) -> bool:
        """Wait up to ``timeout`` s for the thread to put everything and finish (blocking: run
        it in a worker thread); True if it did."""
        return self._finished.wait(timeout)

    # -- on the sender thread ----------------------------------------------------------------

    def _run(self) -> None:
        items, put, wake = self._items, self._put, self._wake
        try:
            while True:
                while items:
                    payload, attachment = items.popleft()
                    self._out_bytes += len(payload)
                    try:
                        put(payload, attachment=attachment)
                    except Exception as exc:  # the session closed under us
                        self._lost(exc)
                    if self._want_room and self._below_half():
                        self._want_room = False
                        self._notify()
                if self._closing:
                    return
                self._idle = True
                wake.clear()
                if items or self._closing:
                    self._idle = False
                    continue
                wake.wait()
        finally:
            with contextlib.suppress(Exception):  # undeclaring after the session closed
                self._finish()
            self._finished.set()

    def _below_half(self) -> bool:
        return (
            len(self._items) <= self._half_count
            and self._in_bytes - self._out_bytes <= self._half_bytes
        )

    def _notify(self) -> None:
        with contextlib.suppress(RuntimeError):  # the loop is closed: nobody waits any more
            self._schedule(self._room_made)

    def _lost(self, exc: Exception) -> None:
        if not self._failed:
            self._failed = True
            _log.warning("%s: a put failed (%s)", self._name, exc)
