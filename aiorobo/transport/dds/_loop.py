"""Handing work from Cyclone's threads to the event loop, one wake-up per batch.

Cyclone calls listeners on its own threads (the binding takes the GIL for them); those only
queue a callable here. The loop runs everything queued so far in one go: a steady stream costs
one cross-thread wake-up per batch, not one per sample. Works on asyncio and trio, whichever
runs the code that creates the :class:`LoopCaller`.

Cyclone's threads are not Python's: each listener call through the binding creates a Python
thread state and deletes it on return, which costs more than the listener itself and stalls the
loop's wake-up behind it (a third of a round trip). :func:`on_dds_thread` wraps a listener so
that its thread keeps one thread state for good (one per Cyclone thread).
"""

from __future__ import annotations

import ctypes
import functools
import logging
import threading
from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

import sniffio

__all__ = ["LoopCaller", "keep_thread_state", "on_dds_thread"]

_log = logging.getLogger("aiorobo.transport.dds")
Call = Callable[[], None]
F = TypeVar("F", bound=Callable[..., Any])
_kept = threading.local()


def keep_thread_state() -> None:
    """Keep the calling thread's Python thread state after the current call returns.

    Called on a thread that Python did not start (a Cyclone thread, inside a listener call):
    one more ``PyGILState_Ensure`` that is never released keeps the thread state, so that
    later calls from this thread reuse it instead of creating and deleting one each time.
    A thread state lives in its own thread-local storage, so this runs once per thread.
    """
    if not getattr(_kept, "kept", False):
        _kept.kept = True
        ctypes.pythonapi.PyGILState_Ensure()


def on_dds_thread(fn: F) -> F:
    """``fn`` as a listener callback for the binding: it keeps its thread's state first."""

    @functools.wraps(fn)
    def listener(*args: Any) -> Any:
        if not getattr(_kept, "kept", False):
            keep_thread_state()
        return fn(*args)

    return listener  # type: ignore[return-value]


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
