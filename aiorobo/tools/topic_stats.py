"""Topic statistics behind ``aiorobo topic hz | bw | delay``: rate, bandwidth and delay over a
sliding window, computed from receive times (and ``header.stamp`` for delay).

The meters are plain classes fed with timestamps (testable without any transport);
:func:`measure` feeds one from a subscription until a count, a duration or cancellation.
"""

from __future__ import annotations

import itertools
import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Protocol

import anyio

from aiorobo.qos import QoS, Reliability

if TYPE_CHECKING:
    from aiorobo import Node

__all__ = [
    "BandwidthMeter",
    "BandwidthSummary",
    "DelayMeter",
    "DelaySummary",
    "Meter",
    "RateMeter",
    "RateSummary",
    "header_stamp_ns",
    "make_meter",
    "measure",
    "stats_qos",
]

NS = 1_000_000_000
#: the default window: how many recent messages the statistics cover
DEFAULT_WINDOW = 10_000


def _spread(values: list[float]) -> tuple[float, float, float, float]:
    """mean, min, max and (population) standard deviation."""
    n = len(values)
    mean = sum(values) / n
    var = sum((v - mean) ** 2 for v in values) / n
    return mean, min(values), max(values), math.sqrt(var)


@dataclass(frozen=True, slots=True)
class RateSummary:
    """Messages per second over the window, and the spread of the periods between them."""

    rate_hz: float
    min_s: float
    max_s: float
    std_dev_s: float
    window: int  #: periods in the window (messages - 1)

    def __str__(self) -> str:
        return (
            f"average rate: {self.rate_hz:.3f}\n"
            f"\tmin: {self.min_s:.3f}s max: {self.max_s:.3f}s "
            f"std dev: {self.std_dev_s:.5f}s window: {self.window}"
        )


@dataclass(frozen=True, slots=True)
class BandwidthSummary:
    """Bytes per second over the window, and the sizes of the messages in it."""

    bytes_per_s: float
    mean_size: float
    min_size: int
    max_size: int
    window: int  #: messages in the window

    def __str__(self) -> str:
        return (
            f"{_size(self.bytes_per_s)}/s from {self.window} messages\n"
            f"\tMessage size mean: {_size(self.mean_size)} min: {_size(self.min_size)} "
            f"max: {_size(self.max_size)}"
        )


@dataclass(frozen=True, slots=True)
class DelaySummary:
    """Receive time minus ``header.stamp``, in seconds, over the window."""

    mean_s: float
    min_s: float
    max_s: float
    std_dev_s: float
    window: int

    def __str__(self) -> str:
        return (
            f"average delay: {self.mean_s:.3f}\n"
            f"\tmin: {self.min_s:.3f}s max: {self.max_s:.3f}s "
            f"std dev: {self.std_dev_s:.5f}s window: {self.window}"
        )


def _size(n: float) -> str:
    for unit, scale in (("MB", 1e6), ("KB", 1e3)):
        if n >= scale:
            return f"{n / scale:.2f} {unit}"
    return f"{n:.0f} B"


class Meter(Protocol):
    """What :func:`measure` feeds: one call per received message."""

    count: int
    needs_message: bool

    def add(self, receive_ns: int, size: int, msg: Any) -> None:
        """Record one message (its receive time, its size in bytes, the message if decoded)."""

    def summary(self) -> Any:
        """The statistics so far, or None before there are enough messages."""


class RateMeter:
    """``topic hz``: periods between receive times over the last ``window`` messages."""

    needs_message = False

    def __init__(self, window: int = DEFAULT_WINDOW) -> None:
        self._times: deque[int] = deque(maxlen=max(window, 1) + 1)
        self.count = 0

    def add(self, receive_ns: int, size: int = 0, msg: Any = None) -> None:
        """Record a message received at ``receive_ns``."""
        self._times.append(receive_ns)
        self.count += 1

    def summary(self) -> RateSummary | None:
        """The rate, or None before two messages."""
        if len(self._times) < 2:
            return None
        t = list(self._times)
        periods = [(b - a) / NS for a, b in itertools.pairwise(t)]
        mean, low, high, std = _spread(periods)
        return RateSummary(1.0 / mean if mean > 0 else math.inf, low, high, std, len(periods))


class BandwidthMeter:
    """``topic bw``: bytes over the time the window spans."""

    needs_message = False

    def __init__(self, window: int = DEFAULT_WINDOW) -> None:
        self._samples: deque[tuple[int, int]] = deque(maxlen=max(window, 1))
        self.count = 0

    def add(self, receive_ns: int, size: int, msg: Any = None) -> None:
        """Record a message of ``size`` bytes received at ``receive_ns``."""
        self._samples.append((receive_ns, size))
        self.count += 1

    def summary(self) -> BandwidthSummary | None:
        """The bandwidth, or None before two messages."""
        if len(self._samples) < 2:
            return None
        sizes = [s for _, s in self._samples]
        span = (self._samples[-1][0] - self._samples[0][0]) / NS
        # the first message opens the window: the bytes after it arrived over the span
        rate = sum(sizes[1:]) / span if span > 0 else math.inf
        return BandwidthSummary(rate, sum(sizes) / len(sizes), min(sizes), max(sizes), len(sizes))


def header_stamp_ns(msg: Any) -> int | None:
    """``msg.header.stamp`` in ns, or None when the message has no header."""
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None or not hasattr(stamp, "sec"):
        return None
    return int(stamp.sec) * NS + int(stamp.nanosec)


class DelayMeter:
    """``topic delay``: receive time minus ``header.stamp`` over the last ``window`` messages."""

    needs_message = True

    def __init__(self, window: int = DEFAULT_WINDOW) -> None:
        self._delays: deque[float] = deque(maxlen=max(window, 1))
        self.count = 0
        self.without_header = 0

    def add(self, receive_ns: int, size: int = 0, msg: Any = None) -> None:
        """Record a message received at ``receive_ns`` (messages without a header are counted
        in :attr:`without_header` and left out)."""
        self.count += 1
        stamp = header_stamp_ns(msg)
        if stamp is None:
            self.without_header += 1
            return
        self._delays.append((receive_ns - stamp) / NS)

    def add_stamp(self, receive_ns: int, stamp_ns: int) -> None:
        """Record a delay from a stamp directly."""
        self.count += 1
        self._delays.append((receive_ns - stamp_ns) / NS)

    def summary(self) -> DelaySummary | None:
        """The delay, or None before a message with a header."""
        if not self._delays:
            return None
        mean, low, high, std = _spread(list(self._delays))
        return DelaySummary(mean, low, high, std, len(self._delays))


def stats_qos(depth: int = 100) -> QoS:
    """Best effort (matches every publisher), KEEP_LAST ``depth``."""
    return QoS(depth=depth, reliability=Reliability.BEST_EFFORT)


def _cdr_size(msg: Any) -> int:
    from aiorobo.codec import serialize

    return len(serialize(msg))


def make_meter(
    kind: Literal["hz", "bw", "delay"], window: int = DEFAULT_WINDOW
) -> RateMeter | BandwidthMeter | DelayMeter:
    """A new meter for ``hz``, ``bw`` or ``delay``."""
    if kind == "hz":
        return RateMeter(window)
    if kind == "bw":
        return BandwidthMeter(window)
    if kind == "delay":
        return DelayMeter(window)
    raise ValueError(f"unknown statistic {kind!r}: choose hz, bw or delay")


async def measure(
    node: Node,
    topic: str,
    meter: RateMeter | BandwidthMeter | DelayMeter,
    *,
    count: int | None = None,
    duration: float | None = None,
    msg_type: Any = None,
    on_message: Callable[[Any], None] | None = None,
    now_ns: Callable[[], int] = time.time_ns,
) -> RateMeter | BandwidthMeter | DelayMeter:
    """Subscribe to ``topic`` and feed ``meter`` until ``count`` messages, ``duration``
    seconds or cancellation (the meter keeps what it saw either way); returns the meter.

    With ``msg_type`` messages are decoded (a DelayMeter needs that; sizes are then the CDR
    sizes); without it a generic subscription reads raw bytes. ``on_message(meter)`` is
    called after every message (to update a live display).
    """
    sub: Any
    if msg_type is not None:
        sub = node.create_subscription(msg_type, topic, qos=stats_qos())
    elif meter.needs_message:
        raise ValueError("topic delay needs the message type to read header.stamp")
    else:
        sub = node.create_generic_subscription(topic, qos=stats_qos())
    size = _cdr_size if msg_type is not None and isinstance(meter, BandwidthMeter) else None
    try:
        with anyio.move_on_after(duration):
            async for item in sub:
                received = now_ns()
                if msg_type is None:  # RawMessage (or bare bytes from the iterator)
                    meter.add(received, len(getattr(item, "data", item)))
                else:
                    meter.add(received, size(item) if size else 0, item)
                if on_message is not None:
                    on_message(meter)
                if count is not None and meter.count >= count:
                    break
    finally:
        sub.close()
    return meter
