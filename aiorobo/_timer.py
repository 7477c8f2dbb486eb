"""Timers: a function called every period on a node's clock (``node.create_timer``)."""

from __future__ import annotations

import inspect
import logging
from collections.abc import Callable
from typing import Any, Protocol

import anyio

from aiorobo.clock import Clock, Rate

__all__ = ["HasClock", "Timer", "wait_for_activity"]


class HasClock(Protocol):
    """What a timer needs of its node: the clock it ticks on, and where a failing call goes
    (the node's ``on_error`` policy, its logger and name), and its activity gate."""

    @property
    def clock(self) -> Clock:
        """The clock the timer ticks on."""
        ...

    @property
    def fqn(self) -> str:
        """The node's name, for the log."""
        ...

    @property
    def on_error(self) -> str:
        """``"log"`` or ``"raise"``: what a failing call does."""
        ...

    @property
    def logger(self) -> logging.Logger:
        """Where a failing call is logged."""
        ...

    def activity_gate(self) -> anyio.Event | None:
        """None, or an event the timer waits for before each call (see Node.activity_gate)."""
        ...


async def wait_for_activity(node: HasClock) -> None:
    """Return once ``node.activity_gate()`` lets periodic work run (at once for a plain node)."""
    while (gate := node.activity_gate()) is not None and not gate.is_set():
        await gate.wait()


class Timer:
    """Calls a function every ``period`` seconds on the node's clock (``node.create_timer``).

    The callback may be sync or async; ticks that pass while it runs are skipped and counted
    in :attr:`missed`. A call that raises is handled by the node's ``on_error`` policy:
    logged and counted in :attr:`failures` (the timer keeps running), or, with ``"raise"``,
    the node stops with the error. ``cancel()`` stops it.
    """

    def __init__(
        self, node: HasClock, period: float, callback: Callable[[], Any], name: str
    ) -> None:
        if not period > 0:
            raise ValueError(f"a timer period must be positive, not {period!r}")
        self.node = node
        self.period = period
        self.callback = callback
        self.name = name
        self.rate: Rate | None = None
        self._scope: anyio.CancelScope | None = None
        self._canceled = False
        #: calls of the callback that raised
        self.failures = 0

    @property
    def missed(self) -> int:
        """Ticks skipped because the callback overran."""
        return self.rate.missed if self.rate else 0

    @property
    def calls(self) -> int:
        """How many times the callback ran."""
        return self.rate.ticks if self.rate else 0

    async def run(self) -> None:
        """Tick until cancelled (the node runs this as one of its handler tasks)."""
        self.rate = Rate(self.node.clock, 1.0 / self.period)
        with anyio.CancelScope() as self._scope:
            if self._canceled:
                return
            ticks = aiter(self.rate)
            await anext(ticks)  # the first tick is due now; timers fire after one period
            async for _ in ticks:
                await wait_for_activity(self.node)
                try:
                    result = self.callback()
                    if inspect.isawaitable(result):
                        await result
                except Exception:
                    if self.node.on_error == "raise":
                        raise
                    self.failures += 1
                    self.node.logger.exception(
                        "timer %s of node %s failed (call %d); it keeps its period",
                        self.name,
                        self.node.fqn,
                        self.calls,
                    )

    def cancel(self) -> None:
        """Stop the timer."""
        self._canceled = True
        if self._scope is not None:
            self._scope.cancel()
