"""Replaying a bag into a test on virtual time.

``await replay(bag, node_or_context, clock=virtual_clock)`` publishes a recorded bag's messages
at their recorded times on a :class:`~aiorobo.testing.VirtualClock`, and ``/clock`` with the
bag's time (for nodes with ``use_sim_time``). Between two messages the clock jumps to the next
recorded time, stopping at every sleeper's wake-up on the way, and the tasks woken run until
they wait again (on asyncio: until no task is ready to run, bounded; elsewhere: the clock's
``settle`` scheduler passes), so a 60 s bag goes through a pipeline as fast as the pipeline
consumes it, and the same bag gives the same outputs in the same order on every run. Messages
recorded at the same time are published together, after one ``/clock`` message (sent while
something subscribes to ``/clock``).
"""

from __future__ import annotations

import asyncio
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import anyio.lowlevel

from aiorobo._context import Context
from aiorobo.clock import VirtualClock
from aiorobo.qos import QoS

if TYPE_CHECKING:
    from aiorobo._node import Node

__all__ = ["ReplaySummary", "replay"]

NS = 1_000_000_000
#: at most this many scheduler passes for the woken tasks to settle, per step (asyncio)
MAX_PASSES = 500


@dataclass
class ReplaySummary:
    """What a replay published: messages per topic, and the bag time it covered (ns)."""

    published: dict[str, int] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0

    @property
    def duration(self) -> float:
        """Seconds of bag time replayed."""
        return (self.end_ns - self.start_ns) / NS


async def replay(
    bag: str | Path,
    target: Node | Context,
    *,
    clock: VirtualClock,
    topics: Iterable[str] | None = None,
    rate: float = 1.0,
    publish_clock: bool = True,
) -> ReplaySummary:
    """Publish the messages of ``bag`` (a directory or ``.mcap``) at their recorded times on
    ``clock``, from ``target`` (a running node, or a context in which a ``/bag_replay`` node
    is started for the replay). ``rate`` > 1 replays faster in virtual time; ``topics`` keeps
    some topics only. The virtual clock is first moved forward to the bag's start time."""
    from aiorobo._node import Node
    from aiorobo.bag import read

    if not rate > 0:
        raise ValueError(f"rate must be positive, not {rate!r}")
    if isinstance(target, Context):
        async with Node("bag_replay", context=target) as node:
            return await _replay(read(bag, topics), node, clock, rate, publish_clock)
    return await _replay(read(bag, topics), target, clock, rate, publish_clock)


async def _settle(clock: VirtualClock) -> None:
    """Let the tasks that are ready run until every one waits again.

    On asyncio the event loop's ready queue says when that is (so a two-stage pipeline costs
    two or three passes per message, not ``settle``); elsewhere, or on a loop without one, the
    clock's own ``settle`` passes.
    """
    try:
        ready = getattr(asyncio.get_running_loop(), "_ready", None)
    except RuntimeError:  # not asyncio
        ready = None
    if ready is None:
        for _ in range(clock.settle):
            await anyio.lowlevel.checkpoint()
        return
    for _ in range(MAX_PASSES):
        if not ready:  # nothing was woken: nothing to wait for
            return
        await anyio.lowlevel.checkpoint()


async def _move_to(clock: VirtualClock, due: int) -> None:
    """Move the clock to ``due``, stopping at every sleeper's wake-up on the way."""
    while True:
        wake = clock.next_deadline_ns()
        if wake is None or wake > due:
            break
        clock.set_ns(wake)
        await _settle(clock)
    clock.set_ns(due)


async def _replay(
    messages: Iterable[tuple[str, Any, int]],
    node: Node,
    clock: VirtualClock,
    rate: float,
    publish_clock: bool,
) -> ReplaySummary:
    from aiorobo._msgs.builtin_interfaces.msg import Time
    from aiorobo._msgs.rosgraph_msgs.msg import Clock as ClockMessage

    summary = ReplaySummary()
    publishers: dict[str, Any] = {}
    clock_pub = None
    if publish_clock:
        clock_pub = node.create_publisher(ClockMessage, "/clock", QoS.clock())
    start_virtual = 0
    instant: int | None = None
    for topic, msg, log_time in messages:
        if not summary.published:
            summary.start_ns = log_time
            if clock.now_ns() < log_time:
                clock.set_ns(log_time)
            start_virtual = clock.now_ns()
        if log_time != instant:
            if instant is not None:
                await _settle(clock)  # the messages of the previous instant go through
            instant = log_time
            due = start_virtual + round((log_time - summary.start_ns) / rate)
            if due > clock.now_ns():
                await _move_to(clock, due)
            if clock_pub is not None and clock_pub.subscription_count:  # sim-time listeners
                sec, nanosec = divmod(log_time, NS)
                await clock_pub.publish(ClockMessage(clock=Time(sec=sec, nanosec=nanosec)))
        pub = publishers.get(topic)
        if pub is None:
            pub = publishers[topic] = node.create_publisher(type(msg), topic, QoS(depth=1000))
        await pub.publish(msg)
        summary.published[topic] = summary.published.get(topic, 0) + 1
        summary.end_ns = log_time
    await _settle(clock)  # let the last messages through
    await clock.advance(0)
    return summary
