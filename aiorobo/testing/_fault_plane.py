"""The fault plane: injected network faults for the contexts of a test.

::

    async with Faults(clock=clock, seed=7) as faults:
        ctx = faults.context()                      # or Context(transport=faults.transport())
        ...
        faults.topic("/scan", loss=0.2, delay=0.01)
        async with faults.partition({"/planner"}, {"/controller"}):
            ...
        crash = faults.crash("/camera")             # ... crash.restore()

One plane wraps one transport (``"memory"`` by default, or a started-on-demand Zenoh
transport, or a :class:`~aiorobo.transport._base.Transport` instance) and hands out views of
it (:class:`~aiorobo.testing.FaultTransport`), one per context. Rules are applied where samples
reach a subscription's queue and where a client sends a request; delays, reorder windows and
timed rules run on the plane's clock (the contexts' clock: a
:class:`~aiorobo.testing.VirtualClock` makes injected latency take no wall time), served by a
task that ``async with faults:`` starts. With no fault in force and nothing recorded the plane
stays out of the zero-copy path.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

import anyio
import anyio.abc

from aiorobo._context import Context
from aiorobo.clock import Clock, SystemClock
from aiorobo.testing._fault_links import FaultClient, FaultLink, FaultSink
from aiorobo.testing._fault_rules import (
    Crash,
    FaultError,
    FaultRule,
    LinkRule,
    Partition,
)
from aiorobo.testing._fault_schedule import TimerLine
from aiorobo.testing._fault_transport import FaultTransport
from aiorobo.transport._base import Sample, Transport
from aiorobo.transport._graph import GraphEvent

if TYPE_CHECKING:
    from aiorobo.testing._flight_recorder import FlightRecorder

__all__ = ["Faults"]

NS = 1_000_000_000


def _size(payload: Any) -> int:
    if isinstance(payload, (bytes, bytearray, memoryview)):
        return len(payload)
    from aiorobo.codec import serialize

    return len(serialize(payload))


class Faults:
    """Fault injection for the contexts of a test (see the module docstring).

    ``Faults(transport="memory", *, clock=None, seed=0, record=False, **transport_options)``.
    ``seed`` seeds every rule that is not given a seed of its own (the n-th rule gets a seed
    derived from it), so a test is reproducible as a whole. ``record=True`` keeps every
    published message and every injected fault for :meth:`write_bag` (the flight recorder).
    """

    def __init__(
        self,
        transport: str | Transport = "memory",
        *,
        clock: Clock | None = None,
        seed: int = 0,
        record: bool = False,
        **transport_options: Any,
    ) -> None:
        # a context builds the transport as it would for itself (never started here)
        self.inner: Transport = Context(transport, **transport_options).transport
        self.clock: Clock = clock if clock is not None else SystemClock()
        self.seed = seed
        self.rules: list[FaultRule] = []
        self.history: list[tuple[int, str]] = []
        #: the rules in force when a rule block was left by an exception (for the report)
        self.at_failure: list[str] | None = None
        self.recorder: FlightRecorder | None = None
        if record:
            from aiorobo.testing._flight_recorder import FlightRecorder

            self.recorder = FlightRecorder(self.clock)
        self.views: list[FaultTransport] = []
        self.timers = TimerLine(self.clock)
        self.idle = not record
        self._link_rules: list[LinkRule] = []
        self._partitions: list[Partition] = []
        self._crashed: dict[str, int] = {}
        self._gid_nodes: dict[bytes, str] = {}
        self._started_views = 0
        self._inner_started = False
        self._tg: anyio.abc.TaskGroup | None = None
        self._count = 0
        self._call_waiters: list[anyio.Event] = []
        self.inner.graph.add_listener(self._on_inner_graph)

    @property
    def recording(self) -> bool:
        """True when the flight recorder keeps every published message."""
        return self.recorder is not None

    # -- lifetime ---------------------------------------------------------------------------

    async def __aenter__(self) -> Faults:
        self._tg = await anyio.create_task_group().__aenter__()
        await self._tg.start(self.timers.run)
        return self

    async def __aexit__(self, *exc_info: Any) -> None:
        tg, self._tg = self._tg, None
        if tg is not None:
            tg.cancel_scope.cancel()
            await tg.__aexit__(None, None, None)
        if self._inner_started:
            self._inner_started = False
            with anyio.CancelScope(shield=True):
                await self.inner.aclose()

    def transport(self) -> FaultTransport:
        """A new view of the wrapped transport, for one context."""
        view = FaultTransport(self)
        self.views.append(view)
        return view

    def context(self, **options: Any) -> Context:
        """A new :class:`~aiorobo.Context` on a view of the wrapped transport and the plane's
        clock."""
        options.setdefault("clock", self.clock)
        return Context(transport=self.transport(), **options)

    async def view_started(self, view: FaultTransport) -> None:
        self._started_views += 1
        if not self._inner_started:
            self._inner_started = True
            await self.inner.start()
        view.sync()

    async def view_closed(self, view: FaultTransport) -> None:
        self._started_views -= 1
        if view in self.views:
            self.views.remove(view)
        if self._started_views == 0 and self._inner_started and self._tg is None:
            self._inner_started = False
            await self.inner.aclose()

    # -- rules ------------------------------------------------------------------------------

    def _next_seed(self, seed: int | None) -> int:
        self._count += 1
        return seed if seed is not None else self.seed * 1_000_003 + self._count

    def topic(self, pattern: str, *, seed: int | None = None, **effects: Any) -> LinkRule:
        """Faults on the topics matching ``pattern`` (a name or a glob): ``delay``,
        ``jitter``, ``loss`` (``force=True`` on reliable subscriptions), ``duplicate``,
        ``reorder`` (a window of samples), ``bandwidth`` (bytes/s)."""
        return self._link_rule("topic", pattern, seed, effects)

    def service(self, pattern: str, *, seed: int | None = None, **effects: Any) -> LinkRule:
        """Faults on calls to the services matching ``pattern``: ``delay`` (the request's
        trip), ``loss`` with ``force=True`` (the request never arrives: the call times out)."""
        return self._link_rule("service", pattern, seed, effects)

    def node(self, node: Any, *, seed: int | None = None, **effects: Any) -> LinkRule:
        """Faults on everything a node publishes, receives and calls."""
        return self._link_rule("node", node, seed, effects)

    def _link_rule(
        self, scope: str, pattern: Any, seed: int | None, effects: dict[str, Any]
    ) -> LinkRule:
        try:
            rule = LinkRule(
                self._rule_changed, scope, pattern, seed=self._next_seed(seed), **effects
            )
        except TypeError as exc:
            raise FaultError(f"unknown fault option: {exc}") from None
        if (
            rule.delay or rule.jitter or rule.reorder or rule.bandwidth
        ) and not self.timers.running:
            raise FaultError(
                "delays, reorder windows and bandwidth caps run on the plane's clock: "
                "enter `async with faults:` first"
            )
        self._link_rules.append(rule)
        return self._add(rule)  # type: ignore[return-value]

    def partition(self, side_a: Iterable[Any] | Any, side_b: Iterable[Any] | Any) -> Partition:
        """Two groups of nodes (names or nodes) that cannot reach each other until healed."""
        rule = Partition(self._rule_changed, side_a, side_b)
        self._partitions.append(rule)
        return self._add(rule)  # type: ignore[return-value]

    def crash(self, node: Any) -> Crash:
        """The node vanishes as if killed with -9: its endpoints leave the graph, its pending
        calls and the calls to its servers fail; :meth:`Crash.restore` brings it back."""
        rule = Crash(self._rule_changed, node)
        fqn = rule.node
        self._crashed[fqn] = self._crashed.get(fqn, 0) + 1
        if self._crashed[fqn] == 1:
            for view in list(self.views):
                view.crash_nodes(fqn, True)
        return self._add(rule)  # type: ignore[return-value]

    def _add(self, rule: FaultRule) -> FaultRule:
        rule.since_ns = self.clock.now_ns()
        rule.schedule_removal = self._removal_for(rule)
        rule.on_failure = self.snapshot_failure
        self.rules.append(rule)
        self.note(f"applied {rule.describe()}")
        self._update_idle()
        self.faults_changed()
        return rule

    def _removal_for(self, rule: FaultRule) -> Callable[[float], None]:
        def schedule(seconds: float) -> None:
            if not self.timers.running:
                raise FaultError(
                    "timed faults run on the plane's clock: enter `async with faults:`"
                )
            self.timers.call_later(seconds, rule.remove)

        return schedule

    def _rule_changed(self, rule: FaultRule, active: bool) -> None:
        assert not active
        rule.until_ns = self.clock.now_ns()
        if rule in self.rules:
            self.rules.remove(rule)
        if isinstance(rule, LinkRule) and rule in self._link_rules:
            self._link_rules.remove(rule)
            rule.flush_windows()
        elif isinstance(rule, Partition) and rule in self._partitions:
            self._partitions.remove(rule)
        elif isinstance(rule, Crash):
            fqn = rule.node
            self._crashed[fqn] -= 1
            if not self._crashed[fqn]:
                del self._crashed[fqn]
                for view in list(self.views):
                    view.crash_nodes(fqn, False)
        self.note(f"removed {rule.describe()}")
        self._update_idle()
        self.faults_changed()

    def clear(self) -> None:
        """Lift every fault in force."""
        for rule in list(self.rules):
            rule.remove()

    def _update_idle(self) -> None:
        self.idle = not (self.rules or self.recording)

    def faults_changed(self) -> None:
        """Tell every view that the faults in force changed."""
        for view in list(self.views):
            view.refresh()

    # -- questions the links ask --------------------------------------------------------------

    def crashed(self, fqn: str) -> bool:
        """True while node ``fqn`` is crashed."""
        return fqn in self._crashed

    def reachable(self, a: str, b: str) -> bool:
        """True if node ``a`` can reach node ``b`` (no partition between them, neither
        crashed)."""
        if a in self._crashed or b in self._crashed:
            return False
        return not any(p.separates(a, b) for p in self._partitions)

    def link_added(self, link: FaultLink) -> None:
        self._gid_nodes[link.info.gid] = link.node
        self._gid_nodes[link.gid] = link.node

    def _publisher_node(self, gid: bytes) -> str | None:
        node = self._gid_nodes.get(gid)
        if node is None:
            for view in self.views:
                info = view.inner.graph.endpoint(gid)
                if info is not None:
                    node = self._gid_nodes[gid] = info.node_fqn
                    break
        return node

    def _on_inner_graph(self, event: GraphEvent) -> None:
        if event.endpoint is not None:
            self._gid_nodes.setdefault(event.endpoint.gid, event.endpoint.node_fqn)
        for view in list(self.views):
            view.on_inner_graph(event)

    # -- applying rules -----------------------------------------------------------------------

    def deliver(self, sink: FaultSink, sample: Sample) -> bool:
        """Decide the fate of ``sample`` on its way into ``sink`` (see :meth:`FaultSink.offer`)."""
        link = sink.link
        if link.dead:
            return True
        pub = self._publisher_node(sample[3].gid)
        sub = link.node
        if pub is not None and not self.reachable(pub, sub):
            return True
        topic = link.info.name
        nodes = (sub,) if pub is None else (sub, pub)
        rules = [r for r in self._link_rules if r.scope != "service" and r.applies(topic, nodes)]
        if not rules:
            return sink.arrive(sample)
        now = self.clock.now_ns()
        due = now
        copies = 1
        reorder: LinkRule | None = None
        for rule in rules:
            rule.stats.seen += 1
            if rule.drops(sink.reliable):
                sink.count_lost(1)
                self.note(f"dropped {topic} #{sample[2]} ({rule.describe()})", quiet=True)
                return True
        for rule in rules:
            delay = rule.delay_ns()
            if delay:
                rule.stats.delayed += 1
                due += delay
            if rule.bandwidth is not None:
                due = rule.transmit_ns(due, _size(sample[0]))
            if rule.duplicates():
                copies += 1
            if rule.reorder and reorder is None:
                reorder = rule
        if copies > 1:
            self.note(f"duplicated {topic} #{sample[2]}", quiet=True)
        if due <= now:
            if reorder is not None:
                for _ in range(copies):
                    reorder.hold(self.timers, sink, sample)
                return True
            accepted = sink.arrive(sample)
            for _ in range(copies - 1):
                sink.arrive(sample)
            return accepted
        for _ in range(copies):
            self.timers.call_at(due, _Arrival(self, sink, sample, reorder))
        return True

    def land(self, sink: FaultSink, sample: Sample, reorder: LinkRule | None) -> None:
        """A delayed sample reaches its sink (through the reorder window, if any)."""
        if sink.closed or sink.link.dead:
            return
        if reorder is not None and reorder.active:
            reorder.hold(self.timers, sink, sample)
            return
        sink.arrive_late(sample)  # a full KEEP_ALL queue loses it (counted)

    async def delay_call(self, service: str, client: str, servers: list[str]) -> None:
        """Apply the service rules to one request: wait out their delays; a lost request
        waits until the caller gives up."""
        nodes = (client, *servers)
        delay = 0
        for rule in self._link_rules:
            if rule.scope == "topic" or not rule.applies(service, nodes):
                continue
            rule.stats.seen += 1
            if rule.drops(reliable=True):
                self.note(f"lost a request to {service} ({rule.describe()})", quiet=True)
                await anyio.sleep_forever()
            delay += rule.delay_ns()
        if delay:
            await self.clock.sleep_until_ns(self.clock.now_ns() + delay)

    # -- calls in flight ---------------------------------------------------------------------

    def calls_in_flight(self, pattern: str = "*") -> int:
        """How many service calls through the plane are waiting for their reply now, on the
        services matching ``pattern``."""
        return sum(len(link.calls) for link in self._clients(pattern))

    async def wait_for_calls(self, pattern: str = "*", count: int = 1) -> None:
        """Wait until at least ``count`` calls on the services matching ``pattern`` are in
        flight (so that a test can inject a fault mid-call); bound it with a timeout."""
        while self.calls_in_flight(pattern) < count:
            event = anyio.Event()
            self._call_waiters.append(event)
            await event.wait()

    def call_started(self) -> None:
        """A client sent a request (wakes :meth:`wait_for_calls`)."""
        waiters, self._call_waiters = self._call_waiters, []
        for event in waiters:
            event.set()

    def _clients(self, pattern: str) -> list[FaultClient]:
        return [
            link
            for view in self.views
            for link in view.links
            if isinstance(link, FaultClient) and fnmatch.fnmatchcase(link.info.name, pattern)
        ]

    # -- the record -----------------------------------------------------------------------------

    def note(self, text: str, *, quiet: bool = False) -> None:
        """Remember a fault event (the report shows rule changes; the recorder keeps all)."""
        now = self.clock.now_ns()
        if not quiet:
            self.history.append((now, text))
        if self.recorder is not None:
            self.recorder.fault(now, text)

    def snapshot_failure(self) -> None:
        """Keep the rules in force now, for a failing test's report."""
        if self.at_failure is None:
            self.at_failure = [r.summary() for r in self.rules]

    def report(self) -> str:
        """The rules in force, and the history of rule changes (clock seconds)."""
        lines = [
            "rules in force at the end: " + (", ".join(r.summary() for r in self.rules) or "none")
        ]
        if self.at_failure is not None:
            lines.append(
                "rules in force when the failure was raised: "
                + (", ".join(self.at_failure) or "none")
            )
        start = self.history[0][0] if self.history else 0
        for when, text in self.history:
            lines.append(f"  +{(when - start) / NS:.6f}s {text}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<Faults over {self.inner.name}: {len(self.rules)} rules, seed {self.seed}>"


class _Arrival:
    """A delayed sample's arrival, as a timer callback."""

    __slots__ = ("plane", "reorder", "sample", "sink")

    def __init__(
        self, plane: Faults, sink: FaultSink, sample: Sample, reorder: LinkRule | None
    ) -> None:
        self.plane = plane
        self.sink = sink
        self.sample = sample
        self.reorder = reorder

    def __call__(self) -> None:
        self.plane.land(self.sink, self.sample, self.reorder)
