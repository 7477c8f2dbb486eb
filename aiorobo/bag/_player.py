"""Playing a bag into the graph: ``await aiorobo.bag.play(node, path, rate=1.0, ...)``.

Messages go out at their recorded log times (scaled by ``rate``) on publishers with the
recorded QoS (adapted over the recorded publishers, as rosbag2 does), through classes that
aiorobo ships or builds from the schemas the bag embeds. ``/clock`` is published at
``clock_hz`` when asked. A :class:`Player` can pause, resume and change rate while playing.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import anyio

from aiorobo.bag._errors import BagError
from aiorobo.bag._info import info
from aiorobo.bag._qos_yaml import adapt_qos
from aiorobo.bag._reader import Bag, BagMessage, TopicSchema
from aiorobo.qos import QoS

if TYPE_CHECKING:
    from aiorobo._node import Node
    from aiorobo._publisher import Publisher

__all__ = ["PlaybackStatus", "Player", "play"]

NS = 1_000_000_000
_PROGRESS_PERIOD = 0.2


@dataclass(frozen=True, slots=True)
class PlaybackStatus:
    """Where playback is: bag time (ns), the bag's start and end, rate, pause, count."""

    bag_time: int
    start: int
    end: int
    rate: float
    paused: bool
    published: int
    loop: int

    def line(self) -> str:
        """A one-line progress display like ``ros2 bag play``'s."""
        state = "PAUSED " if self.paused else "RUNNING"
        sec, nsec = divmod(self.bag_time, NS)
        done = (self.bag_time - self.start) / NS
        total = (self.end - self.start) / NS
        return (
            f"[{state}]  Bag Time {sec}.{nsec:09d}  Duration {done:.3f}/{total:.3f}  "
            f"Rate {self.rate:g}  Published {self.published}"
        )


@dataclass(slots=True)
class PlaySummary:
    """Messages published per (output) topic, and how many loops ran."""

    published: dict[str, int] = field(default_factory=dict)
    loops: int = 0


class Player:
    """Plays a bag on a running node (see :func:`play` for the options)."""

    def __init__(
        self,
        node: Node,
        path: str | Path,
        *,
        rate: float = 1.0,
        loop: bool = False,
        topics: Sequence[str] | None = None,
        start_offset: float = 0.0,
        remap: Mapping[str, str] | None = None,
        clock_hz: float = 0.0,
        paused: bool = False,
        delay: float = 0.0,
        qos_overrides: Mapping[str, QoS] | None = None,
        progress: Callable[[PlaybackStatus], None] | None = None,
    ) -> None:
        if not rate > 0:
            raise BagError(f"--rate must be positive, not {rate}")
        if start_offset < 0:
            raise BagError("--start-offset must be 0 or positive (seconds)")
        if clock_hz < 0:
            raise BagError("--clock must be a positive frequency (Hz)")
        self.node = node
        self.bag = Bag(path)
        self.info = info(path)
        self.rate = rate
        self.loop = loop
        self.topics = None if topics is None else [node.resolve_topic_name(t) for t in topics]
        self.remap = {node.resolve_topic_name(a): b for a, b in (remap or {}).items()}
        self.clock_hz = clock_hz
        self.delay = delay
        self.qos_overrides = dict(qos_overrides or {})
        self.progress = progress
        meta = self.info.metadata
        self.start = meta.starting_time + round(start_offset * NS)
        self.end = meta.end_time
        self.summary = PlaySummary()
        self._paused = paused
        self._changed = anyio.Event()
        self._anchor_bag = self.start
        self._anchor_wall = time.monotonic_ns()
        self._publishers: dict[tuple[str, str], Publisher[Any]] = {}
        self._published = 0
        self._finished = False

    # -- control -----------------------------------------------------------------------------

    @property
    def paused(self) -> bool:
        """True while paused."""
        return self._paused

    def bag_time(self) -> int:
        """The current playback position (ns, on the bag's clock)."""
        if self._paused:
            return self._anchor_bag
        elapsed = time.monotonic_ns() - self._anchor_wall
        return self._anchor_bag + round(elapsed * self.rate)

    def _reanchor(self, bag_time: int) -> None:
        self._anchor_bag = bag_time
        self._anchor_wall = time.monotonic_ns()
        changed, self._changed = self._changed, anyio.Event()
        changed.set()

    def pause(self) -> None:
        """Stop the playback clock (``resume`` continues from the same bag time)."""
        if not self._paused:
            now = self.bag_time()
            self._paused = True
            self._reanchor(now)

    def resume(self) -> None:
        """Continue after :meth:`pause`."""
        if self._paused:
            self._paused = False
            self._reanchor(self._anchor_bag)

    def toggle_pause(self) -> None:
        """Pause if playing, resume if paused."""
        self.resume() if self._paused else self.pause()

    def set_rate(self, rate: float) -> None:
        """Change the playback rate (> 0) from now on."""
        if not rate > 0:
            raise BagError(f"the rate must be positive, not {rate}")
        now = self.bag_time()
        self.rate = rate
        self._reanchor(now)

    def status(self) -> PlaybackStatus:
        """The current :class:`PlaybackStatus`."""
        return PlaybackStatus(
            min(self.bag_time(), self.end),
            self.start,
            self.end,
            self.rate,
            self._paused,
            self._published,
            self.summary.loops,
        )

    # -- playing -----------------------------------------------------------------------------

    def _publisher(self, schema: TopicSchema) -> Publisher[Any]:
        key = (schema.topic, schema.type_name)
        pub = self._publishers.get(key)
        if pub is None:
            cls = self.bag.message_class(schema)
            out = self.remap.get(schema.topic, schema.topic)
            depth = max((q.depth for q in schema.qos_profiles), default=10)
            qos = self.qos_overrides.get(schema.topic) or adapt_qos(schema.qos_profiles, depth)
            pub = self._publishers[key] = self.node.create_publisher(cls, out, qos=qos)
        return pub

    def _create_publishers(self) -> None:
        for topic in self.info.metadata.topics:
            if self.topics is not None and topic.name not in self.topics:
                continue
            schema = self.info.schemas.get((topic.name, topic.type))
            if schema is not None:
                self._publisher(schema)

    async def _wait_for(self, log_time: int) -> None:
        while True:
            if self._paused:
                await self._changed.wait()
                continue
            ahead = log_time - self.bag_time()
            if ahead <= 0:
                return
            changed = self._changed
            with anyio.move_on_after(ahead / self.rate / NS):
                await changed.wait()

    async def _play_once(self) -> None:
        from aiorobo.codec import deserialize

        self._reanchor(self.start)
        for raw in self.bag.raw_messages(self.topics, start=self.start):
            await self._wait_for(raw.log_time)
            await self._publish(raw, deserialize)

    async def _publish(self, raw: BagMessage, deserialize: Callable[[bytes, Any], Any]) -> None:
        pub = self._publisher(raw.schema)
        await pub.publish(deserialize(raw.data, pub.msg_type))
        self._published += 1
        self.summary.published[pub.topic] = self.summary.published.get(pub.topic, 0) + 1

    async def run(self) -> PlaySummary:
        """Play the bag (again and again with ``loop``); returns what was published."""
        self._create_publishers()
        if self.delay > 0:
            await anyio.sleep(self.delay)
        async with anyio.create_task_group() as tg:
            if self.clock_hz:
                tg.start_soon(self._publish_clock)
            if self.progress is not None:
                tg.start_soon(self._report_progress)
            try:
                while True:
                    await self._play_once()
                    self.summary.loops += 1
                    if not self.loop:
                        break
            finally:
                self._finished = True
                tg.cancel_scope.cancel()
        if self.progress is not None:
            self.progress(self.status())
        return self.summary

    async def _publish_clock(self) -> None:
        from aiorobo._msgs.builtin_interfaces.msg import Time
        from aiorobo._msgs.rosgraph_msgs.msg import Clock as ClockMsg

        pub = self.node.create_publisher(ClockMsg, "/clock", qos=QoS.clock())
        period = 1.0 / self.clock_hz
        while True:
            sec, nsec = divmod(min(self.bag_time(), self.end), NS)
            await pub.publish(ClockMsg(clock=Time(sec=sec, nanosec=nsec)))
            await anyio.sleep(period)

    async def _report_progress(self) -> None:
        assert self.progress is not None
        while True:
            self.progress(self.status())
            await anyio.sleep(_PROGRESS_PERIOD)


async def play(node: Node, path: str | Path, **options: Any) -> PlaySummary:
    """Play the bag at ``path`` (directory or .mcap) on ``node`` until its end.

    Options: ``rate`` (> 0), ``loop``, ``topics``, ``start_offset`` (s), ``remap``
    (``{"/old": "/new"}``), ``clock_hz`` (publish ``/clock``), ``paused``, ``delay`` (s before
    the first message), ``qos_overrides`` (``{topic: QoS}``), ``progress`` (a callback of
    :class:`PlaybackStatus`, five times a second).
    """
    return await Player(node, path, **options).run()
