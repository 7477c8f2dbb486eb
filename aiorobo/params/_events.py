"""Parameter change events: bounded per-iterator buffers and synchronous hooks."""

from __future__ import annotations

import collections
import logging
import weakref
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass
from types import TracebackType

import anyio

__all__ = ["EventHub", "ParameterEvent", "ParameterEventStream"]

_log = logging.getLogger("aiorobo.params")

DEFAULT_BUFFER = 100
"""Each change iterator keeps the last 100 events (KEEP_LAST 100, like /parameter_events)."""


@dataclass(frozen=True, slots=True)
class ParameterEvent:
    """One change of a node's parameters (``rcl_interfaces/msg/ParameterEvent``).

    ``new`` and ``changed`` hold ``(name, value)`` pairs, ``deleted`` the names; ``node`` is the
    fully qualified name of the node whose parameters changed.
    """

    new: tuple[tuple[str, object], ...] = ()
    changed: tuple[tuple[str, object], ...] = ()
    deleted: tuple[str, ...] = ()
    node: str = ""


class ParameterEventStream(AsyncIterator[ParameterEvent]):
    """An async iterator over parameter events with its own bounded buffer.

    It receives every event from the moment it was created. When the consumer falls more
    than ``buffer`` events behind, the oldest are dropped and counted in ``dropped``, so a slow
    consumer never blocks ``set()``. Use ``async with`` (or ``aclose()``) to stop receiving.
    """

    def __init__(self, hub: EventHub, buffer: int = DEFAULT_BUFFER) -> None:
        if buffer < 1:
            raise ValueError(f"buffer must be >= 1, got {buffer}")
        self._queue: collections.deque[ParameterEvent] = collections.deque(maxlen=buffer)
        self._wakeup: anyio.Event | None = None
        self._hub: EventHub | None = hub
        self.dropped = 0
        """Events dropped because this iterator fell more than ``buffer`` behind."""
        hub._streams.add(self)

    def _push(self, event: ParameterEvent) -> None:
        if len(self._queue) == self._queue.maxlen:
            self.dropped += 1
        self._queue.append(event)
        if self._wakeup is not None:
            self._wakeup.set()

    def receive_nowait(self) -> ParameterEvent | None:
        """The next buffered event, or None when there is none."""
        return self._queue.popleft() if self._queue else None

    async def __anext__(self) -> ParameterEvent:
        while not self._queue:
            if self._hub is None:
                raise StopAsyncIteration
            if self._wakeup is None or self._wakeup.is_set():
                self._wakeup = anyio.Event()
            await self._wakeup.wait()
        return self._queue.popleft()

    async def aclose(self) -> None:
        """Stop receiving events; buffered ones can still be read, then iteration ends."""
        self.close()

    def close(self) -> None:
        """Synchronous form of :meth:`aclose`."""
        if self._hub is not None:
            self._hub._streams.discard(self)
            self._hub = None
        if self._wakeup is not None:
            self._wakeup.set()

    async def __aenter__(self) -> ParameterEventStream:
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


class EventHub:
    """Fans each event out to the live streams and the synchronous callbacks."""

    def __init__(self) -> None:
        self._streams: weakref.WeakSet[ParameterEventStream] = weakref.WeakSet()
        self._callbacks: list[Callable[[ParameterEvent], object]] = []

    def stream(self, buffer: int = DEFAULT_BUFFER) -> ParameterEventStream:
        """A new stream receiving every event from now on."""
        return ParameterEventStream(self, buffer)

    def subscribe(self, callback: Callable[[ParameterEvent], object]) -> Callable[[], None]:
        """Call ``callback(event)`` synchronously on each change; returns the unsubscriber."""
        self._callbacks.append(callback)

        def unsubscribe() -> None:
            if callback in self._callbacks:
                self._callbacks.remove(callback)

        return unsubscribe

    def publish(self, event: ParameterEvent) -> None:
        """Deliver one event; a failing callback is logged and the others still run."""
        for stream in list(self._streams):
            stream._push(event)
        for callback in list(self._callbacks):
            try:
                callback(event)
            except Exception:
                _log.exception("parameter event callback %r failed", callback)
