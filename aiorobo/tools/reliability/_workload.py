"""The mixed workload of a soak run: nodes, topics at many rates, services and actions.

A :class:`SoakPlan` fixes which node publishes and which subscribes each topic, with which QoS
and at which rate. :func:`run_part` runs the nodes of one part of the plan (all of them on the
memory transport; a third of them in each of three processes on Zenoh) and returns its counts
as a plain dict (JSON-ready, so that worker processes can print it).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Awaitable, Callable
from contextlib import AsyncExitStack
from typing import Any

import anyio

from aiorobo import AioroboError, Context, Node
from aiorobo.qos import History, QoS, Reliability
from aiorobo.tools.reliability._metrics import settled_rss, task_count

__all__ = ["FINISH_WITHIN", "QOS_CLASSES", "SoakPlan", "TopicPlan", "run_part"]

#: the QoS classes a soak mixes, by name
QOS_CLASSES: dict[str, QoS] = {
    "reliable_keep_all": QoS(depth=100, history=History.KEEP_ALL),
    "reliable_keep_last": QoS(depth=10),
    "best_effort_keep_last": QoS(depth=5, reliability=Reliability.BEST_EFFORT),
}
_CLASS_NAMES = list(QOS_CLASSES)
#: how long after the end of a run's traffic its senders may take to finish what they owe
FINISH_WITHIN = 30.0


@dataclasses.dataclass(frozen=True)
class TopicPlan:
    """One topic of the plan: its name, rate, QoS class, publishing and subscribing node."""

    name: str
    rate_hz: float
    qos_class: str
    publisher_node: int
    subscriber_node: int


@dataclasses.dataclass(frozen=True)
class SoakPlan:
    """The mixed traffic: ``nodes`` nodes, ``topics`` topics at rates spread log-evenly from
    ``min_hz`` to ``max_hz`` (times ``rate_scale``), ``services`` services called at
    ``call_hz`` each, ``actions`` action servers receiving goals one after another."""

    nodes: int = 10
    topics: int = 50
    services: int = 5
    actions: int = 2
    min_hz: float = 1.0
    max_hz: float = 1000.0
    rate_scale: float = 1.0
    call_hz: float = 20.0

    def topic_plans(self) -> list[TopicPlan]:
        """Every topic, with a rate, a QoS class and two different nodes."""
        plans = []
        span = math.log(self.max_hz / self.min_hz)
        for i in range(self.topics):
            fraction = i / (self.topics - 1) if self.topics > 1 else 0.0
            rate = self.min_hz * math.exp(span * fraction) * self.rate_scale
            publisher = i % self.nodes
            subscriber = (i + 1 + i // self.nodes) % self.nodes
            if subscriber == publisher:
                subscriber = (subscriber + 1) % self.nodes
            plans.append(TopicPlan(f"/soak/t{i}", rate, _CLASS_NAMES[i % 3], publisher, subscriber))
        return plans

    def offered_rate(self) -> float:
        """Messages per second the plan publishes in total."""
        return sum(t.rate_hz for t in self.topic_plans())

    def scaled(self, scale: float) -> SoakPlan:
        """The same plan with every topic rate multiplied by ``scale``."""
        return dataclasses.replace(self, rate_scale=self.rate_scale * scale)


@dataclasses.dataclass
class _SubscriberCount:
    received: int = 0
    gaps: int = 0
    reordered: int = 0
    last_seq: dict[bytes, int] = dataclasses.field(default_factory=dict)

    def see(self, gid: bytes, seq: int) -> None:
        self.received += 1
        last = self.last_seq.get(gid, 0)
        if seq <= last:
            self.reordered += 1
            return
        self.gaps += seq - last - 1
        self.last_seq[gid] = seq


def _mine(node: int, part: int, parts: int) -> bool:
    return node % parts == part


async def _publish(pub: Any, msg: Any, rate: float, duration: float, sent: dict[str, int]) -> None:
    """Publish at ``rate`` for ``duration`` s, catching up after late wake-ups."""
    start = anyio.current_time()
    period = max(1.0 / rate, 0.005)
    count = 0
    while True:
        elapsed = anyio.current_time() - start
        if elapsed >= duration:
            break
        due = min(int(elapsed * rate) + 1, math.ceil(duration * rate))
        while count < due:
            await pub.publish(msg)
            count += 1
            sent[pub.topic] = count
        await anyio.sleep(period)
    sent[pub.topic] = count


async def _consume(sub: Any, counts: _SubscriberCount) -> None:
    async for _msg, info in sub.with_info():
        counts.see(info.publisher_gid, info.sequence_number)


async def _call(client: Any, request: Any, rate: float, until: float, out: dict[str, int]) -> None:
    while anyio.current_time() < until:
        try:
            response = await client.call(request, timeout=2.0)
            ok = response.sum == request.a + request.b
            out["ok" if ok else "wrong"] += 1
        except AioroboError:
            out["failed"] += 1
        await anyio.sleep(1.0 / rate)


async def _goals(client: Any, goal: Any, until: float, out: dict[str, int]) -> None:
    while anyio.current_time() < until:
        try:
            handle = await client.send_goal(goal, timeout=2.0)
            async for _feedback in handle:
                pass
            await handle.result()
            out["succeeded"] += 1
        except AioroboError:
            out["failed"] += 1
        await anyio.sleep(0.05)


def _servers(node: Node, index: int, plan: SoakPlan, add_type: Any, fib_type: Any) -> None:
    async def add(request: Any) -> Any:
        return add_type.Response(sum=request.a + request.b)

    async def fibonacci(goal: Any) -> Any:
        seq = [0, 1]
        for _ in range(goal.order):
            seq.append(seq[-1] + seq[-2])
            yield fib_type.Feedback(partial_sequence=seq)
            await anyio.sleep(0.01)
        yield fib_type.Result(sequence=seq)

    for s in range(plan.services):
        if (2 * s) % plan.nodes == index:
            node.create_service(add_type, f"/soak/add{s}", add)
    for a in range(plan.actions):
        if (7 + a) % plan.nodes == index:
            node.create_action_server(fib_type, f"/soak/fib{a}", fibonacci)


async def run_part(
    plan: SoakPlan,
    context_options: dict[str, Any],
    *,
    duration: float,
    part: int = 0,
    parts: int = 1,
    drain: float = 1.0,
    ready: Callable[[], Awaitable[None]] | None = None,
    match_timeout: float = 15.0,
    finish_within: float = FINISH_WITHIN,
) -> dict[str, Any]:
    """Run this part's nodes of ``plan`` for ``duration`` s of traffic; return the counts.

    ``context_options`` go to :class:`aiorobo.Context`. Once every endpoint of the part has
    matched its peers, ``ready()`` is awaited (a start barrier across processes); then traffic
    runs for ``duration`` s, subscriptions keep reading until every sender has finished and
    ``drain`` s more, and everything closes.

    A sender that fell behind (a machine slower than the plan) finishes what it owes before
    the subscriptions stop, so that a RELIABLE KEEP_ALL publisher never waits for room in a
    queue nobody reads any more; senders still running ``finish_within`` s after the end of
    the traffic are stopped, and the part says so (``cut_short``) instead of hanging.
    """
    from interfaces.action_tutorials_interfaces.action import Fibonacci
    from interfaces.example_interfaces.srv import AddTwoInts
    from interfaces.std_msgs.msg import String

    tasks_before = task_count()
    topics = plan.topic_plans()
    sent: dict[str, int] = {}
    subs: dict[str, _SubscriberCount] = {}
    stats: dict[str, dict[str, int]] = {}
    calls = {"ok": 0, "wrong": 0, "failed": 0}
    goals = {"succeeded": 0, "failed": 0}
    memory: dict[str, int] = {}
    async with AsyncExitStack() as stack:
        ctx = await stack.enter_async_context(Context(**context_options))
        nodes: dict[int, Node] = {}
        for n in range(plan.nodes):
            if _mine(n, part, parts):
                nodes[n] = await stack.enter_async_context(Node(f"soak{n}", context=ctx))
                _servers(nodes[n], n, plan, AddTwoInts, Fibonacci)
        pubs = [
            (
                nodes[t.publisher_node].create_publisher(
                    String, t.name, qos=QOS_CLASSES[t.qos_class]
                ),
                t,
            )
            for t in topics
            if t.publisher_node in nodes
        ]
        sub_objs = [
            (
                nodes[t.subscriber_node].create_subscription(
                    String, t.name, qos=QOS_CLASSES[t.qos_class]
                ),
                t,
            )
            for t in topics
            if t.subscriber_node in nodes
        ]
        clients = [
            nodes[(2 * s + 5) % plan.nodes].create_client(AddTwoInts, f"/soak/add{s}")
            for s in range(plan.services)
            if (2 * s + 5) % plan.nodes in nodes
        ]
        action_clients = [
            nodes[(a + 2) % plan.nodes].create_action_client(Fibonacci, f"/soak/fib{a}")
            for a in range(plan.actions)
            if (a + 2) % plan.nodes in nodes
        ]
        with anyio.fail_after(match_timeout):
            for pub, _t in pubs:
                await pub.wait_for_subscribers(1)
            for sub, _t in sub_objs:
                await sub.wait_for_publishers(1)
            for client in clients:
                await client.wait_for_service()
            for action in action_clients:
                await action.wait_for_server()
        if ready is not None:
            await ready()
        until = anyio.current_time() + duration
        senders_done = anyio.Event()
        cut_short = False

        async def send() -> None:
            nonlocal cut_short
            with anyio.move_on_after(duration + finish_within) as bound:
                async with anyio.create_task_group() as senders:
                    for pub, t in pubs:
                        senders.start_soon(
                            _publish, pub, String(data=t.name), t.rate_hz, duration, sent
                        )
                    for client in clients:
                        request = AddTwoInts.Request(a=len(clients), b=7)
                        senders.start_soon(_call, client, request, plan.call_hz, until, calls)
                    for action in action_clients:
                        senders.start_soon(_goals, action, Fibonacci.Goal(order=3), until, goals)
            cut_short = bound.cancelled_caught
            senders_done.set()

        async with anyio.create_task_group() as tg:
            tg.start_soon(send)
            async with anyio.create_task_group() as readers:
                for sub, t in sub_objs:
                    subs[t.name] = _SubscriberCount()
                    readers.start_soon(_consume, sub, subs[t.name])
                await anyio.sleep(duration / 2)
                memory["rss_mid"] = settled_rss()
                await anyio.sleep(duration / 2)
                memory["rss_end"] = settled_rss()
                await senders_done.wait()  # a KEEP_ALL publisher behind waits for its reader
                await anyio.sleep(drain)
                readers.cancel_scope.cancel()
        for sub, t in sub_objs:
            s = sub.statistics()
            stats[t.name] = {"received": s.received, "dropped": s.dropped}
    # give closed transports' last callbacks a moment, then count what is left
    await anyio.sleep(0.05)
    tasks_after = task_count()
    return {
        "part": part,
        "sent": sent,
        "received": {
            name: {
                "received": c.received,
                "gaps": c.gaps,
                "reordered": c.reordered,
                "last_seq": max(c.last_seq.values(), default=0),
                **{f"stats_{k}": v for k, v in stats.get(name, {}).items()},
            }
            for name, c in subs.items()
        },
        "calls": calls,
        "goals": goals,
        "rss_mid": memory.get("rss_mid", 0),
        "rss_end": memory.get("rss_end", 0),
        "tasks_before": tasks_before,
        "tasks_after": tasks_after,
        "cut_short": cut_short,
    }
