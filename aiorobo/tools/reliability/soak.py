"""Soak runs: the mixed workload on the memory transport (one process) or on Zenoh (a loopback
router and three worker processes), with the offered load capped at half the measured capacity.

``run_soak(transport, duration)`` returns a :class:`SoakResult`: per QoS class the messages
sent, received and dropped, the calls and goals, each process's RSS growth over the second
half of the run and its task counts before and after. ``SoakResult.problems()`` lists every
broken promise (empty when the run is clean).
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import time
from typing import Any

import anyio

from aiorobo.testing.processes import free_port, stop_process
from aiorobo.testing.zenoh_router import router_environment, router_process, zenoh_options
from aiorobo.tools.reliability._workload import FINISH_WITHIN, QOS_CLASSES, SoakPlan, run_part

__all__ = [
    "FINISH_WITHIN",
    "QOS_CLASSES",
    "RSS_GROWTH_LIMIT",
    "ZENOH_RSS_GROWTH_LIMIT",
    "ClassCounts",
    "SoakPlan",
    "SoakResult",
    "free_port",
    "measure_capacity",
    "router_process",
    "run_part",
    "run_soak",
    "zenoh_options",
]

#: the most a process's RSS may grow over the second half of a soak
RSS_GROWTH_LIMIT = 1 << 20
#: the same on Zenoh: samples waiting in a subscription's Zenoh handler (a bounded number)
#: each hold part of a Zenoh receive buffer, kilobytes however small the sample, and those
#: buffers reach their high-water mark (kept for reuse) at random moments of a run
ZENOH_RSS_GROWTH_LIMIT = 3 << 20


async def measure_capacity(
    context_options: dict[str, Any], seconds: float = 0.5, *, keep_all: bool = False
) -> float:
    """Messages per second one publisher gets through to one subscriber of the same process:
    RELIABLE KEEP_LAST 1000 (the delivery path), or RELIABLE KEEP_ALL with ``keep_all``."""
    from aiorobo import Context, Node
    from aiorobo.qos import History, QoS
    from interfaces.std_msgs.msg import String

    qos = QoS(depth=1000, history=History.KEEP_ALL if keep_all else History.KEEP_LAST)
    async with Context(**context_options) as ctx, Node("capacity", context=ctx) as node:
        pub = node.create_publisher(String, "/capacity", qos=qos)
        sub = node.create_subscription(String, "/capacity", qos=qos)
        await pub.wait_for_subscribers(1, timeout=10)
        msg = String(data="/soak/t0")
        received = 0

        async def read() -> None:
            nonlocal received
            async for _ in sub:
                received += 1

        async with anyio.create_task_group() as tg:
            tg.start_soon(read)
            start = anyio.current_time()
            while anyio.current_time() - start < seconds:
                for _ in range(100):
                    await pub.publish(msg)
            await anyio.sleep(0.1)
            tg.cancel_scope.cancel()
        return received / seconds


@dataclasses.dataclass
class ClassCounts:
    """Messages of one QoS class, summed over its topics."""

    sent: int = 0
    received: int = 0
    dropped: int = 0  #: from sequence-number gaps (and the tail never seen)
    counted_dropped: int = 0  #: what the subscriptions' statistics counted
    reordered: int = 0


@dataclasses.dataclass
class SoakResult:
    """The figures of one soak run."""

    transport: str
    processes: int
    duration: float
    offered_rate: float
    capacity: float  #: msg/s through one RELIABLE KEEP_LAST topic, in one process
    keep_all_capacity: float  #: msg/s through one RELIABLE KEEP_ALL topic, in one process
    classes: dict[str, ClassCounts]
    calls: dict[str, int]
    goals: dict[str, int]
    rss_growth: list[int]
    peak_rss: int
    tasks: list[tuple[int, int]]
    #: processes whose senders had not finished ``FINISH_WITHIN`` s after the traffic's end
    #: (stopped then: a machine too slow for the plan, or a sender that never got its wake-up)
    cut_short: int = 0

    @property
    def rss_limit(self) -> int:
        """The most a process's RSS may grow over the second half, on this transport."""
        return ZENOH_RSS_GROWTH_LIMIT if self.transport == "zenoh" else RSS_GROWTH_LIMIT

    def problems(self) -> list[str]:
        """Every broken promise of the run (empty when it is clean)."""
        found = []
        keep_all = self.classes["reliable_keep_all"]
        if keep_all.received != keep_all.sent:
            found.append(f"RELIABLE KEEP_ALL lost {keep_all.sent - keep_all.received} messages")
        for name, c in self.classes.items():
            if c.sent != c.received + c.dropped or c.reordered:
                found.append(
                    f"{name}: sent {c.sent} != received {c.received} + dropped {c.dropped}"
                )
        for growth in self.rss_growth:
            if growth >= self.rss_limit:
                found.append(f"RSS grew {growth / 1e6:.2f} MB over the second half")
        for before, after in self.tasks:
            if after > before:
                found.append(f"task leak: {before} tasks before, {after} after")
        if self.cut_short:
            found.append(
                f"senders of {self.cut_short} process(es) had not finished {FINISH_WITHIN:g} s "
                "after the end of the traffic and were stopped"
            )
        if self.calls["failed"] or self.calls["wrong"]:
            found.append(f"service calls failed: {self.calls}")
        if self.goals["failed"]:
            found.append(f"goals failed: {self.goals}")
        return found

    def lines(self) -> list[str]:
        """The figures, as text."""
        out = [
            f"soak on {self.transport} ({self.processes} process(es)), {self.duration:g} s, "
            f"offered {self.offered_rate:,.0f} msg/s; measured capacity {self.capacity:,.0f} "
            f"msg/s (KEEP_ALL {self.keep_all_capacity:,.0f} msg/s per process)",
        ]
        for name, c in self.classes.items():
            out.append(
                f"  {name:<22} sent {c.sent:>8,} received {c.received:>8,} "
                f"dropped {c.dropped:>6,} (counted {c.counted_dropped:,})"
            )
        out.append(
            f"  services ok {self.calls['ok']:,} failed {self.calls['failed']:,}; goals "
            f"succeeded {self.goals['succeeded']:,} failed {self.goals['failed']:,}"
        )
        growth = ", ".join(f"{g / 1e3:+.0f} kB" for g in self.rss_growth)
        out.append(
            f"  RSS growth over the second half: {growth}; peak {self.peak_rss / 1e6:.1f} MB"
        )
        out.append(f"  tasks before/after: {self.tasks}")
        return out


def _combine(
    plan: SoakPlan,
    parts: list[dict[str, Any]],
    transport: str,
    duration: float,
    capacities: tuple[float, float],
) -> SoakResult:
    sent: dict[str, int] = {}
    received: dict[str, dict[str, int]] = {}
    for part in parts:
        sent.update(part["sent"])
        received.update(part["received"])
    classes = {name: ClassCounts() for name in QOS_CLASSES}
    for topic in plan.topic_plans():
        c = classes[topic.qos_class]
        n_sent = sent.get(topic.name, 0)
        got = received.get(topic.name, {})
        c.sent += n_sent
        c.received += got.get("received", 0)
        c.dropped += got.get("gaps", 0) + max(n_sent - got.get("last_seq", 0), 0)
        c.counted_dropped += got.get("stats_dropped", 0)
        c.reordered += got.get("reordered", 0)
    return SoakResult(
        transport=transport,
        processes=len(parts),
        duration=duration,
        offered_rate=plan.offered_rate(),
        capacity=capacities[0],
        keep_all_capacity=capacities[1],
        classes=classes,
        calls={k: sum(p["calls"][k] for p in parts) for k in ("ok", "wrong", "failed")},
        goals={k: sum(p["goals"][k] for p in parts) for k in ("succeeded", "failed")},
        rss_growth=[p["rss_end"] - p["rss_mid"] for p in parts],
        peak_rss=max(p["rss_end"] for p in parts),
        tasks=[(p["tasks_before"], p["tasks_after"]) for p in parts],
        cut_short=sum(1 for p in parts if p.get("cut_short")),
    )


def _capped(plan: SoakPlan, capacity: float, keep_all: float, processes: int) -> SoakPlan:
    """``plan``, slowed down if needed so that it offers at most half of ``capacity`` in all,
    and each process at most half of ``keep_all`` on its RELIABLE KEEP_ALL topics."""
    offered = plan.offered_rate()
    keep_all_offered = sum(
        t.rate_hz for t in plan.topic_plans() if t.qos_class == "reliable_keep_all"
    )
    scale = min(1.0, capacity / 2 / offered, keep_all * processes / 2 / keep_all_offered)
    if scale >= 1.0:
        return plan
    # a hair under: the scaled rates, summed in floating point, must not exceed the cap
    return plan.scaled(scale * (1 - 1e-9))


async def _capacities(options: dict[str, Any]) -> tuple[float, float]:
    return await measure_capacity(options), await measure_capacity(options, keep_all=True)


async def _soak_memory(plan: SoakPlan, duration: float, drain: float) -> SoakResult:
    options = {"transport": "memory"}
    capacity, keep_all = await _capacities(options)
    plan = _capped(plan, capacity, keep_all, 1)
    part = await run_part(plan, options, duration=duration, drain=drain)
    return _combine(plan, [part], "memory", duration, (capacity, keep_all))


def _read_result(proc: subprocess.Popen[str], timeout: float) -> dict[str, Any]:
    assert proc.stdout is not None
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        if line.startswith("result "):
            return dict(json.loads(line[len("result ") :]))
    raise RuntimeError(f"soak worker {proc.args!r} gave no result")


def _soak_zenoh(plan: SoakPlan, duration: float, drain: float, processes: int) -> SoakResult:
    with router_process() as endpoint:
        options = zenoh_options(endpoint)
        capacity, keep_all = anyio.run(_capacities, options)
        plan = _capped(plan, capacity, keep_all, processes)
        workers = [
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "aiorobo.tools.reliability",
                    "worker",
                    "--endpoint",
                    endpoint,
                    "--part",
                    str(k),
                    "--parts",
                    str(processes),
                    "--duration",
                    str(duration),
                    "--drain",
                    str(drain),
                    "--scale",
                    repr(plan.rate_scale),
                ],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
                env=router_environment(),
            )
            for k in range(processes)
        ]
        try:
            for proc in workers:
                assert proc.stdout is not None
                line = proc.stdout.readline()
                if not line.startswith("ready"):
                    raise RuntimeError(f"soak worker did not get ready: {line!r}")
            for proc in workers:
                assert proc.stdin is not None
                proc.stdin.write("go\n")
                proc.stdin.flush()
            parts = [_read_result(p, duration + FINISH_WITHIN + drain + 30) for p in workers]
        finally:
            for proc in workers:
                stop_process(proc)
    return _combine(plan, parts, "zenoh", duration, (capacity, keep_all))


def run_soak(
    transport: str = "memory",
    duration: float = 60.0,
    *,
    plan: SoakPlan | None = None,
    processes: int = 3,
    drain: float = 1.0,
    backend: str = "asyncio",
) -> SoakResult:
    """Run the mixed workload for ``duration`` s on ``transport`` ("memory" or "zenoh"; the
    memory soak runs on ``backend``, "asyncio" or "trio")."""
    plan = plan or SoakPlan()
    if transport == "memory":
        return anyio.run(_soak_memory, plan, duration, drain, backend=backend)
    if transport == "zenoh":
        return _soak_zenoh(plan, duration, drain, processes)
    raise ValueError(f"unknown soak transport {transport!r} (memory or zenoh)")


async def run_worker(
    endpoint: str, part: int, parts: int, duration: float, drain: float, scale: float
) -> dict[str, Any]:
    """One worker process of a Zenoh soak: prints ``ready``, waits for ``go`` on stdin."""

    async def ready() -> None:
        print("ready", flush=True)
        await anyio.to_thread.run_sync(sys.stdin.readline)

    plan = SoakPlan(rate_scale=scale)
    return await run_part(
        plan, zenoh_options(endpoint), duration=duration, part=part, parts=parts,
        drain=drain, ready=ready,
    )  # fmt: skip
