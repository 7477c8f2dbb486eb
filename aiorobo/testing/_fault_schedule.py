"""A timer line on a context's clock: callbacks due at a clock time, run in due order.

The fault plane delays samples, flushes reorder windows and lifts timed rules through one
:class:`TimerLine`: a heap of ``(due_ns, order, callback)`` served by one task that sleeps on
the clock until the earliest entry is due. Under a :class:`~aiorobo.testing.VirtualClock` the
sleep is a virtual one, so ten seconds of injected latency pass as fast as the clock is
advanced; entries due at the same time run in the order they were added (deterministic).
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable

import anyio
import anyio.abc

from aiorobo.clock import Clock

__all__ = ["TimerLine"]


class TimerLine:
    """Callbacks run at clock times, by one task started with :meth:`run`."""

    def __init__(self, clock: Clock) -> None:
        self.clock = clock
        self._heap: list[tuple[int, int, Callable[[], None]]] = []
        self._order = itertools.count()
        self._changed = anyio.Event()
        self._running = False

    @property
    def running(self) -> bool:
        """True while the serving task runs."""
        return self._running

    def __len__(self) -> int:
        return len(self._heap)

    def call_at(self, due_ns: int, callback: Callable[[], None]) -> None:
        """Run ``callback`` once the clock reaches ``due_ns``."""
        first = self._heap[0][0] if self._heap else None
        heapq.heappush(self._heap, (due_ns, next(self._order), callback))
        if first is None or due_ns < first:
            self._changed.set()

    def call_later(self, seconds: float, callback: Callable[[], None]) -> None:
        """Run ``callback`` after ``seconds`` on the clock."""
        self.call_at(self.clock.now_ns() + round(seconds * 1e9), callback)

    def run_due(self) -> None:
        """Run every callback that is due now, in due order."""
        heap = self._heap
        while heap and heap[0][0] <= self.clock.now_ns():
            heapq.heappop(heap)[2]()

    def flush(self) -> None:
        """Run every callback now, due or not (used when the plane closes)."""
        heap = self._heap
        while heap:
            heapq.heappop(heap)[2]()

    async def run(
        self, *, task_status: anyio.abc.TaskStatus[None] = anyio.TASK_STATUS_IGNORED
    ) -> None:
        """Serve the line until cancelled."""
        self._running = True
        task_status.started()
        try:
            while True:
                self.run_due()
                changed = self._changed = anyio.Event()
                if not self._heap:
                    await changed.wait()
                    continue
                async with anyio.create_task_group() as tg:
                    tg.start_soon(self._wake_at, self._heap[0][0], tg.cancel_scope)
                    await changed.wait()  # an earlier entry came: sleep again, shorter
                    tg.cancel_scope.cancel()
        finally:
            self._running = False

    async def _wake_at(self, due_ns: int, scope: anyio.CancelScope) -> None:
        await self.clock.sleep_until_ns(due_ns)
        scope.cancel()
