"""The fault model: what a rule matches, what it does to a sample, and how it is undone.

A :class:`FaultRule` is a handle on one injected fault that is in force from its creation until
it is removed: ``rule.remove()``, ``with rule:`` / ``async with rule:`` (removed on leaving the
block), or ``rule.lasting(seconds)`` (removed after that long on the context's clock). Three
kinds exist:

- :class:`LinkRule` (``faults.topic``, ``faults.service``, ``faults.node``): delay (fixed, plus
  a seeded Gaussian jitter), loss, duplication, reordering within a window of samples and a
  bandwidth cap, on the topics, services or nodes whose names match a pattern;
- :class:`Partition` (``faults.partition``): two groups of nodes that cannot reach each other;
- :class:`Crash` (``faults.crash``): a node that vanished as if killed with -9.

Every random decision comes from the rule's own ``random.Random(seed)``, so the same rules with
the same seeds, applied to the same traffic, drop, duplicate and delay the same samples.
"""

from __future__ import annotations

import fnmatch
import math
import random
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from aiorobo._errors import AioroboError
from aiorobo.testing._fault_schedule import TimerLine

__all__ = [
    "Crash",
    "FaultError",
    "FaultRule",
    "LinkRule",
    "Partition",
    "RuleStats",
    "node_name",
]


class FaultError(AioroboError, ValueError):
    """A fault rule was given values it cannot apply (a probability outside [0, 1], a
    negative delay, an empty partition side, ...)."""


def node_name(node: Any) -> str:
    """A node's fully qualified name, from a name (``"/planner"``, ``"planner"``) or a node."""
    fqn = getattr(node, "fqn", node)
    if not isinstance(fqn, str) or not fqn.strip("/"):
        raise FaultError(f"a node is named by its fully qualified name or the node, not {node!r}")
    return fqn if fqn.startswith("/") else "/" + fqn


def _probability(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
        raise FaultError(f"{name} is a probability in [0, 1], not {value!r}")
    return float(value)


def _seconds(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise FaultError(f"{name} is a number of seconds >= 0, not {value!r}")
    if math.isinf(value):
        raise FaultError(f"{name} must be finite")
    return float(value)


@dataclass
class RuleStats:
    """What a rule did so far: samples it saw, dropped, duplicated, delayed, reordered."""

    seen: int = 0
    dropped: int = 0
    duplicated: int = 0
    delayed: int = 0
    reordered: int = 0
    spared_reliable: int = 0  #: samples not dropped because the subscription is reliable
    calls_failed: int = 0


class FaultRule:
    """One injected fault, in force until removed (see the module docstring)."""

    kind = "rule"

    def __init__(self, on_change: Callable[[FaultRule, bool], None]) -> None:
        self._on_change = on_change
        self.active = True
        self.stats = RuleStats()
        #: clock time (ns) the rule was applied and removed at (set by the fault plane)
        self.since_ns = 0
        self.until_ns: int | None = None
        #: called when a ``with rule:`` block is left by an exception (set by the plane)
        self.on_failure: Callable[[], None] | None = None
        #: removes the rule after some seconds on the plane's clock (set by the plane)
        self.schedule_removal: Callable[[float], None] | None = None

    def remove(self) -> None:
        """Lift the fault (idempotent)."""
        if self.active:
            self.active = False
            self._on_change(self, False)

    def lasting(self, seconds: float) -> FaultRule:
        """Lift the fault after ``seconds`` on the context's clock; returns the rule."""
        if self.schedule_removal is None:
            raise FaultError("this rule is not attached to a fault plane")
        self.schedule_removal(_seconds("lasting", seconds))
        return self

    def describe(self) -> str:
        """One line saying what the rule does."""
        return self.kind

    def summary(self) -> str:
        """:meth:`describe` with what the rule did so far."""
        return self.describe()

    def __enter__(self) -> FaultRule:
        return self

    def __exit__(self, *exc_info: object) -> None:
        if exc_info[0] is not None and self.on_failure is not None:
            self.on_failure()
        self.remove()

    async def __aenter__(self) -> FaultRule:
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        self.__exit__(*exc_info)

    def __repr__(self) -> str:
        state = "active" if self.active else "removed"
        return f"<{type(self).__name__} {self.describe()} ({state})>"


class LinkRule(FaultRule):
    """Delay, loss, duplication, reordering and a bandwidth cap on matching traffic.

    ``scope`` is ``"topic"``, ``"service"`` or ``"node"``; ``pattern`` a fully qualified name
    or a glob (``"/robot1/*"``). A node rule applies to samples its node publishes or receives
    and to its calls. ``loss`` applies to best-effort subscriptions; ``force=True`` applies it to
    reliable ones too (a broken link: a reliable transport would otherwise retransmit).
    """

    def __init__(
        self,
        on_change: Callable[[FaultRule, bool], None],
        scope: str,
        pattern: str,
        *,
        seed: int,
        delay: float = 0.0,
        jitter: float = 0.0,
        loss: float = 0.0,
        force: bool = False,
        duplicate: float = 0.0,
        reorder: int = 0,
        reorder_hold: float = 0.05,
        bandwidth: float | None = None,
    ) -> None:
        super().__init__(on_change)
        if scope == "node":
            pattern = node_name(pattern)
        elif not isinstance(pattern, str) or not pattern:
            raise FaultError(f"a {scope} rule needs a name or a glob pattern, not {pattern!r}")
        elif not pattern.startswith(("/", "*")):
            pattern = "/" + pattern
        self.kind = scope
        self.scope = scope
        self.pattern = pattern
        self.seed = seed
        self.delay = _seconds("delay", delay)
        self.jitter = _seconds("jitter", jitter)
        self.loss = _probability("loss", loss)
        self.force = bool(force)
        self.duplicate = _probability("duplicate", duplicate)
        if isinstance(reorder, bool) or not isinstance(reorder, int) or reorder < 0:
            raise FaultError(f"reorder is a window of samples (an int >= 0), not {reorder!r}")
        self.reorder = reorder
        self.reorder_hold = _seconds("reorder_hold", reorder_hold)
        if bandwidth is not None and (
            isinstance(bandwidth, bool)
            or not isinstance(bandwidth, (int, float))
            or not 0 < bandwidth < math.inf
        ):
            raise FaultError(f"bandwidth is a positive number of bytes/s, not {bandwidth!r}")
        self.bandwidth = None if bandwidth is None else float(bandwidth)
        self.rng = random.Random(seed)
        #: samples held back by the reorder window, per sink (insertion-ordered)
        self._windows: dict[Any, list[Any]] = {}
        self._window_gen: dict[Any, int] = {}
        #: when the capped link is free again (ns on the context's clock)
        self.link_free_ns = 0
        self._glob = any(c in pattern for c in "*?[")

    def matches_name(self, name: str) -> bool:
        """True if ``name`` (a topic, service or node FQN) is covered by the pattern."""
        if self._glob:
            return fnmatch.fnmatchcase(name, self.pattern)
        return name == self.pattern

    def applies(self, name: str, nodes: Iterable[str]) -> bool:
        """True if the rule covers traffic on ``name`` between ``nodes``."""
        if self.scope == "node":
            return any(self.matches_name(n) for n in nodes)
        return self.matches_name(name)

    # -- decisions, each from the rule's own random stream -----------------------------------

    def drops(self, reliable: bool) -> bool:
        """Whether this sample is lost (counted in the rule's stats)."""
        if not self.loss:
            return False
        lost = self.rng.random() < self.loss
        if lost and reliable and not self.force:
            self.stats.spared_reliable += 1
            return False
        if lost:
            self.stats.dropped += 1
        return lost

    def delay_ns(self) -> int:
        """This sample's delay: ``delay`` plus Gaussian jitter (never negative)."""
        if not self.jitter:
            return round(self.delay * 1e9)
        return max(0, round(self.rng.gauss(self.delay, self.jitter) * 1e9))

    def duplicates(self) -> bool:
        """Whether this sample is delivered twice."""
        if self.duplicate and self.rng.random() < self.duplicate:
            self.stats.duplicated += 1
            return True
        return False

    def transmit_ns(self, now_ns: int, size: int) -> int:
        """When a sample of ``size`` bytes that is ready at ``now_ns`` has crossed the capped
        link (it queues behind the samples before it)."""
        assert self.bandwidth is not None
        start = max(now_ns, self.link_free_ns)
        self.link_free_ns = start + round(size * 1e9 / self.bandwidth)
        return self.link_free_ns

    # -- the reorder window ----------------------------------------------------------------

    def hold(self, timers: TimerLine, sink: Any, sample: Any) -> None:
        """Hold ``sample`` in ``sink``'s window; a full window goes out in a seeded shuffled
        order, and a window that does not fill goes out in order after ``reorder_hold`` s."""
        window = self._windows.setdefault(sink, [])
        window.append(sample)
        if len(window) >= self.reorder:
            self._release(sink, shuffle=True)
        elif len(window) == 1:
            gen = self._window_gen.get(sink, 0)
            timers.call_later(self.reorder_hold, lambda: self._expire(sink, gen))

    def _expire(self, sink: Any, gen: int) -> None:
        if self._window_gen.get(sink, 0) == gen:
            self._release(sink, shuffle=False)

    def _release(self, sink: Any, *, shuffle: bool) -> None:
        window = self._windows.pop(sink, [])
        self._window_gen[sink] = self._window_gen.get(sink, 0) + 1
        if shuffle:
            order = list(window)
            self.rng.shuffle(order)
            self.stats.reordered += sum(1 for a, b in zip(order, window, strict=True) if a is not b)
            window = order
        for sample in window:
            sink.arrive_late(sample)

    def flush_windows(self) -> None:
        """Let every held sample go, in order (the rule was removed)."""
        for sink in list(self._windows):
            self._release(sink, shuffle=False)

    def describe(self) -> str:
        parts = [f"{self.scope} {self.pattern}"]
        if self.delay or self.jitter:
            parts.append(f"delay={self.delay:g}s" + (f"±{self.jitter:g}s" if self.jitter else ""))
        if self.loss:
            parts.append(f"loss={self.loss:g}" + (" (forced on reliable)" if self.force else ""))
        if self.duplicate:
            parts.append(f"duplicate={self.duplicate:g}")
        if self.reorder:
            parts.append(f"reorder={self.reorder}")
        if self.bandwidth is not None:
            parts.append(f"bandwidth={self.bandwidth:g}B/s")
        parts.append(f"seed={self.seed}")
        return " ".join(parts)

    def summary(self) -> str:
        s = self.stats
        counts = f"seen {s.seen}, dropped {s.dropped}, duplicated {s.duplicated}"
        if s.spared_reliable:
            counts += f", spared on reliable {s.spared_reliable}"
        return f"{self.describe()} [{counts}]"


class Partition(FaultRule):
    """Two groups of nodes that cannot reach each other until healed (:meth:`heal`)."""

    kind = "partition"

    def __init__(
        self,
        on_change: Callable[[FaultRule, bool], None],
        side_a: Iterable[Any],
        side_b: Iterable[Any],
    ) -> None:
        super().__init__(on_change)
        self.side_a = frozenset(node_name(n) for n in _nodes(side_a))
        self.side_b = frozenset(node_name(n) for n in _nodes(side_b))
        if not self.side_a or not self.side_b:
            raise FaultError("a partition needs at least one node on each side")
        both = self.side_a & self.side_b
        if both:
            raise FaultError(f"a node cannot be on both sides of a partition: {sorted(both)}")

    def separates(self, a: str, b: str) -> bool:
        """True if nodes ``a`` and ``b`` are on opposite sides."""
        return (a in self.side_a and b in self.side_b) or (a in self.side_b and b in self.side_a)

    def heal(self) -> None:
        """End the partition (the same as :meth:`remove`)."""
        self.remove()

    def describe(self) -> str:
        return f"partition {sorted(self.side_a)} | {sorted(self.side_b)}"


class Crash(FaultRule):
    """A node that vanished as if killed with -9; :meth:`restore` brings it back."""

    kind = "crash"

    def __init__(self, on_change: Callable[[FaultRule, bool], None], node: Any) -> None:
        super().__init__(on_change)
        self.node = node_name(node)

    def restore(self) -> None:
        """Bring the node back (its endpoints are announced and matched again)."""
        self.remove()

    def describe(self) -> str:
        return f"crash {self.node}"


def _nodes(side: Iterable[Any]) -> Iterable[Any]:
    if isinstance(side, str) or hasattr(side, "fqn"):
        return (side,)
    return side
