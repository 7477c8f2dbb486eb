"""Handing work from Cyclone's threads to the event loop, one wake-up per batch.

Cyclone calls listeners on its own threads (the binding takes the GIL for them); those only
queue a callable here. The loop runs everything queued so far in one go: a steady stream costs
one cross-thread wake-up per batch, not one per sample. Works on asyncio and trio, whichever
runs the code that creates the :class:`LoopCaller`.
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable

import sniffio

__all__ = ["LoopCaller"]

_log = logging.getLogger("aiorobo.transport.dds")
Call = Callable[[], None]


class LoopCaller:
    """Runs callables on the loop's thread, queued from any thread, in arrival order."""

    def __init__(self) -> None:
        self._calls: deque[Call] = deque()
        self._due = False
        self._closed = False
        self._library = sniffio.current_async_library()
        self.loop_thread = threading.get_ident()
        if self._library == "trio":
            import trio

            token = trio.lowlevel.current_trio_token()
            self._threadsafe: Callable[[Call], object] = token.run_sync_soon
            self._later: Callable[[float, Call], object] = self._trio_later
            self._trio_token = token
        else:
            import asyncio

            loop = asyncio.get_running_loop()
            self._threadsafe = loop.call_soon_threadsafe
            self._later = loop.call_later

    def _trio_later(self, delay: float, fn: Call) -> None:
        timer = threading.Timer(delay, lambda: self.call_soon(fn))
        timer.daemon = True
        timer.start()

    def call_soon(self, fn: Call) -> None:
        """Run ``fn()`` on the loop soon (exceptions are logged, never raised)."""
        self._calls.append(fn)
        if self._due or self._closed:
            return
        self._due = True
        try:
            self._threadsafe(self._run)
        except RuntimeError:  # the loop is closed (trio's RunFinishedError is one too)
            self._due = False

    def call_later(self, delay: float, fn: Call) -> None:
        """Run ``fn()`` on the loop after ``delay`` seconds (from the loop's thread only)."""
        if not self._closed:
            self._later(delay, lambda: self.call_soon(fn))

    def close(self) -> None:
        """Run nothing more."""
        self._closed = True
        self._calls.clear()

    def _run(self) -> None:
        local = sniffio.thread_local
        previous, local.name = local.name, self._library
        try:
            calls = self._calls
            while calls:
                fn = calls.popleft()
                try:
                    fn()
                except Exception:
                    _log.exception("a DDS event handler failed")
        finally:
            self._due = False
            local.name = previous
        if self._calls and not self._closed:  # queued between the last pop and the reset
            self._due = True
            self._threadsafe(self._run)
