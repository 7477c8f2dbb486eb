"""message_filters for aiorobo: time synchronization of several topics, and a time cache.

``async for image, info in approximate_time(image_sub, info_sub, queue_size=10, slop=0.1):``
yields tuples of messages (one per subscription, in the order given) whose ``header.stamp``
match, following ROS's policies:

- :func:`exact_time`: message_filters' ExactTime (identical stamps);
- :func:`approximate_time`: message_filters' ApproximateTime (the C++ pivot/candidate
  algorithm: sets in time order, each message used once, the tightest set around each pivot).
  ``slop`` (rclpy's name) and ``max_interval`` (C++'s ``max_interval_duration``) both bound
  the spread of a set, in seconds; the smaller one applies; None means unbounded.

Synchronizers read their subscriptions directly (no task of their own between iterations);
each subscription's QoS depth should be at least ``queue_size``. :class:`Cache` keeps the last
``cache_size`` messages of a subscription sorted by stamp.
"""

from __future__ import annotations

import bisect
from collections.abc import AsyncIterator, Sequence
from typing import Any

import anyio

from aiorobo._errors import ClosedError, WouldBlock
from aiorobo._subscription import Subscription
from aiorobo.filters._policies import (
    NS,
    ApproximateTimePolicy,
    ExactTimePolicy,
    StampOf,
    header_stamp_ns,
)

__all__ = [
    "ApproximateTimePolicy",
    "Cache",
    "ExactTimePolicy",
    "Synchronizer",
    "approximate_time",
    "exact_time",
    "header_stamp_ns",
]

Policy = ExactTimePolicy | ApproximateTimePolicy


class Synchronizer:
    """An async iterator of synchronized tuples over subscriptions (see :func:`exact_time`).

    Iteration ends when one of the subscriptions closes. ``dropped`` counts what the policy
    discarded (incomplete tuples for ExactTime, queue overflows for ApproximateTime).
    """

    def __init__(self, subscriptions: Sequence[Subscription[Any]], policy: Policy) -> None:
        self.subscriptions = list(subscriptions)
        self.policy = policy
        self._ready: list[tuple[Any, ...]] = []

    @property
    def dropped(self) -> int:
        """Messages (ApproximateTime) or incomplete tuples (ExactTime) discarded so far."""
        return self.policy.dropped

    def __aiter__(self) -> Synchronizer:
        return self

    def _feed_waiting(self) -> bool:
        """Feed every message already queued; True if any was."""
        fed = False
        for index, sub in enumerate(self.subscriptions):
            while True:
                try:
                    msg = sub.receive_nowait()
                except (WouldBlock, ClosedError):
                    break
                fed = True
                self._ready.extend(self.policy.add(index, msg))
        return fed

    async def _wait_any(self) -> None:
        """Wait until some subscription has a message, and feed it (each waiter takes at most
        one message, and one that is cancelled has taken none)."""
        got: list[tuple[int, Any]] = []
        closed: list[int] = []

        async def wait(index: int, sub: Subscription[Any], scope: anyio.CancelScope) -> None:
            try:
                msg = await sub.receive()
            except ClosedError:
                closed.append(index)
            else:
                got.append((index, msg))
            scope.cancel()

        async with anyio.create_task_group() as tg:
            for index, sub in enumerate(self.subscriptions):
                tg.start_soon(wait, index, sub, tg.cancel_scope)
        for index, msg in got:
            self._ready.extend(self.policy.add(index, msg))
        if closed and not got:
            raise StopAsyncIteration

    async def __anext__(self) -> tuple[Any, ...]:
        while not self._ready:
            if any(sub.closed for sub in self.subscriptions):
                raise StopAsyncIteration
            if not self._feed_waiting():
                await self._wait_any()
        return self._ready.pop(0)


def _interval_ns(*bounds: float | None) -> int | None:
    given = [b for b in bounds if b is not None]
    if any(b < 0 for b in given):
        raise ValueError(f"slop and max_interval must be >= 0, not {given}")
    return round(min(given) * NS) if given else None


def exact_time(
    *subscriptions: Subscription[Any], queue_size: int = 10, stamp: StampOf = header_stamp_ns
) -> Synchronizer:
    """Tuples of messages with identical stamps (message_filters' TimeSynchronizer)."""
    return Synchronizer(subscriptions, ExactTimePolicy(len(subscriptions), queue_size, stamp))


def approximate_time(
    *subscriptions: Subscription[Any],
    queue_size: int = 10,
    slop: float | None = 0.1,
    max_interval: float | None = None,
    age_penalty: float = 0.1,
    lower_bounds: Sequence[float] | None = None,
    stamp: StampOf = header_stamp_ns,
) -> Synchronizer:
    """Tuples of messages with close stamps (message_filters' ApproximateTimeSynchronizer).

    ``lower_bounds`` (seconds per subscription) are ROS's inter-message lower bounds.
    """
    bounds = None if lower_bounds is None else [round(b * NS) for b in lower_bounds]
    policy = ApproximateTimePolicy(
        len(subscriptions),
        queue_size,
        _interval_ns(slop, max_interval),
        age_penalty=age_penalty,
        lower_bounds=bounds,
        stamp=stamp,
    )
    return Synchronizer(subscriptions, policy)


class Cache:
    """The last ``cache_size`` messages of a subscription, sorted by stamp (message_filters'
    Cache). Times are nanoseconds (ints) or seconds (floats).

    Messages come from :meth:`add`, from ``await cache.run()`` (reads ``sub`` until it closes)
    or, without a task, from the messages already waiting in ``sub``, which every query takes
    first.
    """

    def __init__(
        self,
        sub: Subscription[Any] | None = None,
        cache_size: int = 1,
        *,
        stamp: StampOf = header_stamp_ns,
    ) -> None:
        if isinstance(cache_size, bool) or not isinstance(cache_size, int) or cache_size < 1:
            raise ValueError(f"cache_size must be an int >= 1, not {cache_size!r}")
        self.sub = sub
        self.cache_size = cache_size
        self.stamp = stamp
        self._stamps: list[int] = []
        self._messages: list[Any] = []

    def add(self, msg: Any) -> None:
        """Insert ``msg`` at its place in time (after equal stamps), evicting the oldest."""
        while len(self._messages) >= self.cache_size:
            del self._stamps[0], self._messages[0]
        t = self.stamp(msg)
        at = bisect.bisect_right(self._stamps, t)
        self._stamps.insert(at, t)
        self._messages.insert(at, msg)

    async def run(self) -> None:
        """Add every message of the subscription until it closes."""
        if self.sub is None:
            raise ValueError("this cache has no subscription to read")
        async for msg in self.sub:
            self.add(msg)

    def _take_waiting(self) -> None:
        if self.sub is None:
            return
        while True:
            try:
                self.add(self.sub.receive_nowait())
            except (WouldBlock, ClosedError):
                return

    def __len__(self) -> int:
        self._take_waiting()
        return len(self._messages)

    def get_interval(self, start: float, end: float) -> list[Any]:
        """Messages with ``start <= stamp <= end``, oldest first."""
        self._take_waiting()
        lo = bisect.bisect_left(self._stamps, _ns(start))
        hi = bisect.bisect_right(self._stamps, _ns(end))
        return self._messages[lo:hi]

    def get_surrounding_interval(self, start: float, end: float) -> list[Any]:
        """As :meth:`get_interval`, plus the latest message before ``start`` and the first
        after ``end`` (ROS's getSurroundingInterval)."""
        self._take_waiting()
        if not self._stamps:
            return []
        first = max(0, bisect.bisect_right(self._stamps, _ns(start)) - 1)
        last = min(len(self._stamps) - 1, max(first, bisect.bisect_left(self._stamps, _ns(end))))
        return self._messages[first : last + 1]

    def get_elem_before(self, time: float) -> Any | None:
        """The newest message with ``stamp <= time`` (None if none)."""
        self._take_waiting()
        at = bisect.bisect_right(self._stamps, _ns(time))
        return self._messages[at - 1] if at else None

    def get_elem_after(self, time: float) -> Any | None:
        """The oldest message with ``stamp >= time`` (None if none)."""
        self._take_waiting()
        at = bisect.bisect_left(self._stamps, _ns(time))
        return self._messages[at] if at < len(self._messages) else None

    def get_latest_time(self) -> int | None:
        """The newest stamp in the cache, in ns (None when empty)."""
        self._take_waiting()
        return self._stamps[-1] if self._stamps else None

    def get_oldest_time(self) -> int | None:
        """The oldest stamp in the cache, in ns (None when empty)."""
        self._take_waiting()
        return self._stamps[0] if self._stamps else None

    def __aiter__(self) -> AsyncIterator[Any]:
        return self._iterate()

    async def _iterate(self) -> AsyncIterator[Any]:
        """Add and yield each message of the subscription as it arrives."""
        if self.sub is None:
            raise ValueError("this cache has no subscription to read")
        async for msg in self.sub:
            self.add(msg)
            yield msg


def _ns(time: float) -> int:
    """Nanoseconds of an int (ns), a float (s) or a builtin_interfaces Time."""
    if isinstance(time, int):
        return time
    if isinstance(time, float):
        return round(time * NS)
    return int(time.sec) * NS + int(time.nanosec)
