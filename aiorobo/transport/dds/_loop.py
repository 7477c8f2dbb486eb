"""Handing work from Cyclone's threads to the event loop, one wake-up per batch.

Cyclone calls listeners on its own threads (the binding takes the GIL for them); those only
queue a callable here. The loop runs everything queued so far in one go: a steady stream costs
one cross-thread wake-up per batch, not one per sample. Works on asyncio and trio, whichever
runs the code that creates the :class:`LoopCaller`.

On an asyncio loop that watches file descriptors (Linux's default loop), the wake-up is an
eventfd the loop reads: one syscall on each side, where ``call_soon_threadsafe`` costs a
handle, a socket send, and two receives (one of them failing) on the loop besides. A round trip
has a wake-up at each end, so this is a sizeable part of DDS latency. Elsewhere (trio, loops
without ``add_reader``, systems without eventfd) it is the loop's own thread-safe call.

Cyclone's threads are not Python's: each listener call through the binding creates a Python
thread state and deletes it on return, which costs more than the listener itself and stalls the
loop's wake-up behind it (a third of a round trip). :func:`on_dds_thread` wraps a listener so
that its thread keeps one thread state for good (one per Cyclone thread).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import logging
import os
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
    """Runs callables on the loop's thread, queued from any thread, in arrival order.

    :meth:`close` it on the loop when nothing should run any more, and :meth:`release` it once
    no other thread can call it (its DDS entities are deleted).
    """

    def __init__(self) -> None:
        self._calls: deque[Call] = deque()
        self._due = False
        self._closed = False
        self._library = sniffio.current_async_library()
        self.loop_thread = threading.get_ident()
        self._wake_fd = -1
        self._loop: Any = None
        if self._library == "trio":
            import trio

            token = trio.lowlevel.current_trio_token()
            self._threadsafe: Callable[[Call], object] = token.run_sync_soon
            self._again: Callable[[Call], object] = token.run_sync_soon
            self._later: Callable[[float, Call], object] = self._trio_later
            self._trio_token = token
        else:
            import asyncio

            loop = asyncio.get_running_loop()
            self._threadsafe = loop.call_soon_threadsafe
            self._again = loop.call_soon
            self._later = loop.call_later
            self._watch(loop)

    @property
    def wake_fd(self) -> int:
        """The eventfd that wakes the loop (-1 where the loop's own thread-safe call does)."""
        return self._wake_fd

    def _watch(self, loop: Any) -> None:
        """Wake ``loop`` through an eventfd it watches, where the loop and the system can."""
        eventfd = getattr(os, "eventfd", None)
        if eventfd is None:
            return
        fd = eventfd(0, os.EFD_NONBLOCK | os.EFD_CLOEXEC)
        try:
            loop.add_reader(fd, self._woken)
        except (NotImplementedError, AttributeError, ValueError, OSError):
            os.close(fd)  # a loop that watches no file descriptors (Windows' proactor)
            return
        self._wake_fd, self._loop = fd, loop
        self._threadsafe = self._poke

    def _poke(self, _fn: Call) -> None:
        try:  # noqa: SIM105 (contextlib.suppress costs a context manager on the hot path)
            os.eventfd_write(self._wake_fd, 1)
        except OSError:  # released: nothing runs any more
            pass

    def _woken(self) -> None:
        try:  # noqa: SIM105 (contextlib.suppress costs three calls on the hot path)
            os.eventfd_read(self._wake_fd)
        except BlockingIOError:  # read already (a wake-up that raced with the last one)
            pass
        self._run()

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

    def call_next(self, fn: Call) -> None:
        """Run ``fn()`` after the loop's other ready callbacks (from the loop's thread only;
        exceptions are logged, never raised)."""
        if not self._closed:
            self._again(functools.partial(self._run_one, fn))

    def _run_one(self, fn: Call) -> None:
        if self._closed:
            return
        local = sniffio.thread_local
        previous, local.name = local.name, self._library
        try:
            fn()
        except Exception:
            _log.exception("a DDS event handler failed")
        finally:
            local.name = previous

    def call_later(self, delay: float, fn: Call) -> None:
        """Run ``fn()`` on the loop after ``delay`` seconds (from the loop's thread only)."""
        if not self._closed:
            self._later(delay, lambda: self.call_soon(fn))

    def close(self) -> None:
        """Run nothing more (on the loop's thread)."""
        self._closed = True
        self._calls.clear()
        if self._loop is not None:
            with contextlib.suppress(Exception):
                self._loop.remove_reader(self._wake_fd)
            self._loop = None

    def release(self) -> None:
        """Free the wake-up's file descriptor, once no other thread calls :meth:`call_soon`
        (after :meth:`close`)."""
        self.close()
        fd, self._wake_fd = self._wake_fd, -1
        if fd >= 0:
            os.close(fd)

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
            self._again(self._run)
