"""Replaying a bag into a test on virtual time.

``await replay(bag, node_or_context, clock=virtual_clock)`` publishes a recorded bag's messages
at their recorded times on a :class:`~aiorobo.testing.VirtualClock`, and ``/clock`` with the
bag's time (for nodes with ``use_sim_time``). Between two messages the clock jumps to the next
recorded time, stopping at every sleeper's wake-up on the way, and the tasks woken run until
they wait again: until every wake-up the runtime counted (a message for a waiting reader, a
clock sleeper's time, a service request or reply, a handler task started, a fairness yield:
:mod:`aiorobo._wakeups`) has been taken, the same way on every anyio backend. So a 60 s bag
goes through a pipeline as fast as the pipeline consumes it, and the same bag gives the same
outputs in the same order on every run. Messages recorded at the same time are published
together, after one ``/clock`` message (sent while something subscribes to ``/clock``).
"""

from __future__ import annotations

import types
from collections.abc import Awaitable, Callable, Generator, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import anyio.lowlevel
import sniffio

from aiorobo._context import Context
from aiorobo._message import sealed_factory
from aiorobo._wakeups import IN_FLIGHT, thread_count
from aiorobo.clock import VirtualClock
from aiorobo.qos import QoS

if TYPE_CHECKING:
    from aiorobo._node import Node

__all__ = ["ReplaySummary", "replay"]

NS = 1_000_000_000
INT32_MAX = 2**31 - 1
#: at most this many scheduler passes for the woken tasks to settle, per step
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
    from aiorobo.bag import Bag

    if not rate > 0:
        raise ValueError(f"rate must be positive, not {rate!r}")
    messages = Bag(bag).messages(topics)  # (read(), without its generator in between)
    if isinstance(target, Context):
        async with Node("bag_replay", context=target) as node:
            return await _replay(messages, node, clock, rate, publish_clock)
    return await _replay(messages, target, clock, rate, publish_clock)


def _checkpoint_of_this_loop() -> Callable[[], Awaitable[None]]:
    """The backend's own checkpoint (on asyncio ``asyncio.sleep(0)``, which is what anyio's
    checkpoint does there, without the backend look-up per call)."""
    if sniffio.current_async_library() == "asyncio":
        return _asyncio_checkpoint
    return anyio.lowlevel.checkpoint


@types.coroutine
def _asyncio_checkpoint() -> Generator[None, None, None]:
    yield  # what asyncio.sleep(0) does: back to the event loop for one pass


async def _settle(checkpoint: Callable[[], Awaitable[None]]) -> None:
    """Let the tasks the runtime woke run until every one waits again.

    The runtime counts its wake-ups in flight (a message for a waiting reader, a clock
    sleeper's time, a fairness yield: :mod:`aiorobo._wakeups`); each pass lets the woken tasks
    run, and those they wake in turn, so a two-stage pipeline costs two passes per message.
    Bounded, in case a task keeps yielding.
    """
    for _ in range(MAX_PASSES):
        if IN_FLIGHT.pending <= 0:
            return
        await checkpoint()


async def _move_to(
    clock: VirtualClock, due: int, checkpoint: Callable[[], Awaitable[None]]
) -> None:
    """Move the clock to ``due``, stopping at every sleeper's wake-up on the way."""
    while True:
        wake = clock.next_deadline_ns()
        if wake is None or wake > due:
            break
        clock.set_ns(wake)
        await _settle(checkpoint)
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

    make_time, make_clock = sealed_factory(Time), sealed_factory(ClockMessage)
    summary = ReplaySummary()
    checkpoint = _checkpoint_of_this_loop()
    #: per topic: [its publisher, messages published]
    per_topic: dict[str, list[Any]] = {}
    clock_pub = None
    if publish_clock:
        clock_pub = node.create_publisher(ClockMessage, "/clock", QoS.clock())
    for _ in range(clock.settle):  # tasks started just before the replay reach their first wait
        await checkpoint()
    start_bag = start_virtual = 0
    instant: int | None = None
    # looked up once: the loop below runs once per message
    in_flight, now_ns, next_deadline_ns, set_ns = (
        thread_count(),
        clock.now_ns,
        clock.next_deadline_ns,
        clock.set_ns,
    )
    for topic, msg, log_time in messages:
        if log_time != instant:
            if instant is None:  # the first message: the clock starts at the bag's start
                summary.start_ns = start_bag = log_time
                if now_ns() < log_time:
                    set_ns(log_time)
                start_virtual = now_ns()
            elif in_flight.pending > 0:  # the previous instant's messages go through (_settle)
                passes = 0
                while in_flight.pending > 0 and passes < MAX_PASSES:
                    await checkpoint()
                    passes += 1
            instant = log_time
            offset = log_time - start_bag
            due = start_virtual + (offset if rate == 1.0 else round(offset / rate))
            if due > now_ns():
                wake = next_deadline_ns()
                if wake is None or wake > due:
                    set_ns(due)
                else:
                    await _move_to(clock, due, checkpoint)
            if clock_pub is not None and clock_pub.subscription_count:  # sim-time listeners
                sec, nanosec = divmod(log_time, NS)
                if sec <= INT32_MAX:  # valid fields: built without validation (5x cheaper)
                    tick = make_clock({"clock": make_time({"sec": sec, "nanosec": nanosec})})
                else:  # past 2038: the validating constructor says what is wrong
                    tick = ClockMessage(clock=Time(sec=sec, nanosec=nanosec))
                await clock_pub.publish(tick)
        entry = per_topic.get(topic)
        if entry is None:
            pub = node.create_publisher(type(msg), topic, QoS(depth=1000))
            entry = per_topic[topic] = [pub, 0]
        await entry[0].publish(msg)
        entry[1] += 1
    summary.published = {topic: count for topic, (_, count) in per_topic.items()}
    if instant is not None:
        summary.end_ns = instant
    await _settle(checkpoint)  # let the last messages through
    await clock.advance(0)
    return summary
