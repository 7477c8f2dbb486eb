"""Wake-ups in flight: how many tasks the runtime's own primitives made ready to run that have
not run yet.

A channel that wakes its reader, a room waiter woken by a take, a
:class:`~aiorobo.clock.ManualClock` sleeper whose time came, a service request handed to an
idle worker or its reply handed to the caller, a handler task spawned by a node, and a reader
or publisher yielding to the scheduler for fairness each count one here until the task they
concern runs again. When the count is zero, every task that the runtime woke has run and waits
again: what a driver of virtual time (``aiorobo.testing.replay``) waits for before it moves
the clock on. It is kept the same way on every anyio backend and reads nothing private of the
event loop. (Tasks woken by other means, such as a test's own events, are not counted.)

The count is per thread (each thread runs its own event loop).
"""

from __future__ import annotations

import threading

import anyio
import anyio.lowlevel

__all__ = [
    "IN_FLIGHT",
    "ThisThreadCount",
    "WakeCount",
    "set_counted",
    "thread_count",
    "wait_counted",
    "yield_counted",
]


class WakeCount:
    """One thread's count of wake-ups whose task has not run yet (``pending``)."""

    __slots__ = ("pending",)

    def __init__(self) -> None:
        self.pending = 0

    def idle(self) -> bool:
        """True when every task woken by the runtime has run since."""
        return self.pending <= 0


class _Counts(threading.local):
    """Each thread's own :class:`WakeCount`."""

    def __init__(self) -> None:
        self.count = WakeCount()


_COUNTS = _Counts()


def thread_count() -> WakeCount:
    """This thread's count, for a path that counts per message to keep (every read of a
    thread-local attribute looks the thread up first: a channel keeps its thread's count, a
    replay its own)."""
    return _COUNTS.count


class ThisThreadCount:
    """The count of the thread that reads it (:data:`IN_FLIGHT`), looked up on each use."""

    __slots__ = ()

    @property
    def pending(self) -> int:
        """Wake-ups in flight in this thread."""
        return _COUNTS.count.pending

    @pending.setter
    def pending(self, value: int) -> None:
        _COUNTS.count.pending = value

    def idle(self) -> bool:
        """True when every task woken by the runtime in this thread has run since."""
        return _COUNTS.count.pending <= 0


#: the count of the thread that reads it (each thread sees its own)
IN_FLIGHT = ThisThreadCount()


def set_counted(event: anyio.Event) -> None:
    """Set ``event``, which one task waits on with :func:`wait_counted`, counting the
    wake-up in flight until that task runs (an event already set is left alone)."""
    if not event.is_set():
        event.set()
        _COUNTS.count.pending += 1


async def wait_counted(event: anyio.Event) -> None:
    """Wait for ``event`` (its one waiter), taking the wake-up :func:`set_counted` counted.

    A waiter cancelled first sets the event itself, uncounted, so that a later
    :func:`set_counted` counts nothing that no task would take.
    """
    try:
        await event.wait()
    finally:
        if event.is_set():
            _COUNTS.count.pending -= 1
        else:
            event.set()


async def yield_counted() -> None:
    """A checkpoint (a fairness yield) that counts its task in flight until it runs again."""
    count = _COUNTS.count
    count.pending += 1
    try:
        await anyio.lowlevel.checkpoint()
    finally:
        count.pending -= 1
