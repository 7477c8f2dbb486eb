"""Clocks, rates and timers.

- :class:`SystemClock`: ROS time without simulation (the wall clock, ``time.time_ns``).
- :class:`SteadyClock`: monotonic time, never jumps.
- :class:`ManualClock`: time that moves only when told (``set``/``advance``): the base of sim
  time (driven by ``/clock``) and of :class:`VirtualClock`, which tests advance instantly.

Every clock sleeps until an absolute time, so that :class:`Rate` and timers never drift:
tick ``n`` is due at ``start + n * period``; after an overrun, the latest due slot fires at
once and the earlier ones are skipped and counted in :attr:`Rate.missed`.
"""

from __future__ import annotations

import abc
import enum
import heapq
import itertools
import math
import time
from collections.abc import AsyncIterator
from typing import Any

import anyio
import anyio.lowlevel

from aiorobo._wakeups import set_counted, wait_counted, yield_counted

__all__ = [
    "Clock",
    "ClockType",
    "ManualClock",
    "Rate",
    "SteadyClock",
    "SystemClock",
    "VirtualClock",
]

NS = 1_000_000_000


class ClockType(enum.Enum):
    """ROS 2's clock kinds."""

    ROS_TIME = "ros_time"
    SYSTEM_TIME = "system_time"
    STEADY_TIME = "steady_time"


class Clock(abc.ABC):
    """A source of time that tasks can sleep on."""

    clock_type: ClockType = ClockType.ROS_TIME

    @abc.abstractmethod
    def now_ns(self) -> int:
        """The current time in nanoseconds."""

    @abc.abstractmethod
    async def sleep_until_ns(self, deadline_ns: int) -> None:
        """Sleep until the clock reads at least ``deadline_ns``."""

    def now(self) -> Any:
        """The current time as a ``builtin_interfaces/msg/Time`` message."""
        from aiorobo._msgs.builtin_interfaces.msg import Time

        sec, nanosec = divmod(self.now_ns(), NS)
        return Time(sec=sec, nanosec=nanosec)

    def now_seconds(self) -> float:
        """The current time in seconds."""
        return self.now_ns() / NS

    async def sleep(self, seconds: float) -> None:
        """Sleep for ``seconds`` of this clock's time."""
        await self.sleep_until_ns(self.now_ns() + round(seconds * NS))

    def rate(self, hz: float) -> Rate:
        """An async iterator ticking ``hz`` times per second (see :class:`Rate`)."""
        return Rate(self, hz)


class _RealClock(Clock):
    async def sleep_until_ns(self, deadline_ns: int) -> None:
        while True:
            remaining = deadline_ns - self.now_ns()
            if remaining <= 0:
                await anyio.lowlevel.checkpoint()
                return
            await anyio.sleep(remaining / NS)
            if self.now_ns() >= deadline_ns:
                return


class SystemClock(_RealClock):
    """Wall-clock ROS time (``time.time_ns``)."""

    clock_type = ClockType.ROS_TIME

    def now_ns(self) -> int:
        return time.time_ns()


class SteadyClock(_RealClock):
    """Monotonic time: for measuring intervals; never jumps."""

    clock_type = ClockType.STEADY_TIME

    def now_ns(self) -> int:
        return time.monotonic_ns()


class ManualClock(Clock):
    """A clock whose time is set from outside (``/clock`` messages, or a test).

    Sleepers wait on events kept in a heap ordered by deadline; moving the time forward wakes
    every sleeper whose deadline has come. Time never moves backwards through :meth:`set_ns`
    unless ``allow_backwards`` is given (a rewound simulation).
    """

    def __init__(self, start_ns: int = 0) -> None:
        self._now = start_ns
        self._sleepers: list[tuple[int, int, anyio.Event]] = []
        self._order = itertools.count()

    def now_ns(self) -> int:
        return self._now

    async def sleep_until_ns(self, deadline_ns: int) -> None:
        if deadline_ns <= self._now:
            await yield_counted()
            return
        event = anyio.Event()
        heapq.heappush(self._sleepers, (deadline_ns, next(self._order), event))
        await wait_counted(event)  # a cancelled sleeper's event is set: skipped below

    def next_deadline_ns(self) -> int | None:
        """When the earliest sleeper wakes, or None if nobody sleeps."""
        while self._sleepers and self._sleepers[0][2].is_set():
            heapq.heappop(self._sleepers)
        return self._sleepers[0][0] if self._sleepers else None

    def set_ns(self, now_ns: int, *, allow_backwards: bool = False) -> None:
        """Move the time to ``now_ns`` and wake every sleeper that is due."""
        if now_ns < self._now and not allow_backwards:
            return
        self._now = now_ns
        sleepers = self._sleepers
        while sleepers and sleepers[0][0] <= now_ns:
            set_counted(heapq.heappop(sleepers)[2])  # in flight until the sleeper runs


class VirtualClock(ManualClock):
    """A test clock that jumps time instantly, so rate, timer, deadline and lifespan tests run
    in milliseconds and never flake.

    ``await clock.advance(2.5)`` moves time forward to each pending wake-up in turn, letting
    the woken tasks run (``settle`` scheduler passes) before the next jump.
    """

    def __init__(self, start: float = 1_700_000_000.0, *, settle: int = 20) -> None:
        super().__init__(round(start * NS))
        self.settle = settle

    async def _let_tasks_run(self) -> None:
        for _ in range(self.settle):
            await anyio.lowlevel.checkpoint()

    async def advance(self, seconds: float) -> None:
        """Move time forward by ``seconds``, stopping at every wake-up on the way."""
        if seconds < 0:
            raise ValueError("a VirtualClock cannot go backwards")
        target = self._now + round(seconds * NS)
        await self._let_tasks_run()
        while True:
            due = self.next_deadline_ns()
            if due is None or due > target:
                break
            self.set_ns(due)
            await self._let_tasks_run()
        self.set_ns(target)
        await self._let_tasks_run()


class Rate:
    """Ticks ``0, 1, 2, ...`` at a fixed rate on a clock, without drift.

    The first tick comes at once. After a loop body that overruns, the latest slot that is
    already due fires at once and the earlier ones are skipped, counted in :attr:`missed`.
    """

    def __init__(self, clock: Clock, hz: float) -> None:
        if isinstance(hz, bool) or not isinstance(hz, (int, float)) or not hz > 0:
            raise ValueError(f"a rate must be a positive number of Hz, not {hz!r}")
        if math.isinf(hz):
            raise ValueError("a rate must be finite")
        self.clock = clock
        self.period_ns = max(1, round(NS / hz))
        self.missed = 0
        self.ticks = 0

    def __aiter__(self) -> AsyncIterator[int]:
        return self._run()

    async def _run(self) -> AsyncIterator[int]:
        start = self.clock.now_ns()
        slot = 0
        while True:
            yield self.ticks
            self.ticks += 1
            slot += 1
            due = start + slot * self.period_ns
            now = self.clock.now_ns()
            if now >= due + self.period_ns:
                skipped = (now - due) // self.period_ns
                self.missed += skipped
                slot += skipped
                due = start + slot * self.period_ns
            await self.clock.sleep_until_ns(due)
