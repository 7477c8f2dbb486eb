"""Recording live topics into a bag: ``async with aiorobo.bag.record(node, ...) as recorder``.

CDR bytes are written as received through generic subscriptions (never re-serialized), with
the receive time as ``log_time`` and the source timestamp as ``publish_time``. With no topic
list every topic with a publisher is recorded, including topics that appear later (graph
changes). Chunks are flushed at least every ``flush_interval`` seconds, so a recorder killed
without warning loses at most about that much.
"""

from __future__ import annotations

import contextlib
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import anyio
import anyio.abc

from aiorobo._errors import ClosedError, InterfaceError
from aiorobo._subscription import GenericSubscription
from aiorobo.bag._errors import BagError
from aiorobo.bag._metadata import BagMetadata
from aiorobo.bag._qos_yaml import adapt_qos
from aiorobo.bag._writer import BagWriter, default_bag_name
from aiorobo.graph import GraphEventKind
from aiorobo.transport._graph import EndpointKind

if TYPE_CHECKING:
    from aiorobo._node import Node

__all__ = ["RecordSummary", "Recorder", "record", "type_definition"]

DEFAULT_QUEUE_DEPTH = 1000
#: how long recording waits for a node to describe a type unknown here
LEARN_TIMEOUT = 2.0


def type_definition(type_name: str) -> tuple[str, str]:
    """``(concatenated ros2msg text, RIHS01 hash)`` of a known type; ``("", "")`` if unknown."""
    from aiorobo._registry import get_interface, message_definition

    try:
        cls = get_interface(type_name)
        return message_definition(cls), str(getattr(cls, "__ros_hash__", ""))
    except InterfaceError:
        return "", ""


def _hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/"))


@dataclass(slots=True)
class RecordSummary:
    """What a recording wrote: the bag directory, its metadata, drops per topic."""

    path: Path
    metadata: BagMetadata
    dropped: dict[str, int] = field(default_factory=dict)

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic."""
        counts: dict[str, int] = {}
        for topic in self.metadata.topics:
            counts[topic.name] = counts.get(topic.name, 0) + topic.message_count
        return counts

    def __str__(self) -> str:
        meta = self.metadata
        lines = [
            f"Recorded {meta.message_count} messages on {len(self.message_counts)} topics in "
            f"{meta.duration / 1e9:.3f} s into {self.path} ({len(meta.files)} file(s))"
        ]
        width = max((len(t) for t in self.message_counts), default=0)
        for topic, count in sorted(self.message_counts.items()):
            lost = self.dropped.get(topic, 0)
            extra = f"  ({lost} dropped)" if lost else ""
            lines.append(f"  {topic:<{width}}  {count}{extra}")
        return "\n".join(lines)


class Recorder:
    """Records topics of a running node's graph into a bag directory (see :func:`record`)."""

    def __init__(
        self,
        node: Node,
        topics: Sequence[str] | None = None,
        output: str | Path | None = None,
        *,
        exclude: str | None = None,
        include_hidden: bool = False,
        max_bag_size: int = 0,
        max_bag_duration: float = 0.0,
        compression: str = "zstd",
        chunk_size: int = 1 << 20,
        flush_interval: float = 1.0,
        queue_depth: int = DEFAULT_QUEUE_DEPTH,
    ) -> None:
        if not flush_interval > 0:
            raise BagError("flush_interval must be positive (seconds)")
        self.node = node
        self.topics = None if topics is None else [node.resolve_topic_name(t) for t in topics]
        try:
            self._exclude = re.compile(exclude) if exclude else None
        except re.error as exc:
            raise BagError(f"invalid --exclude regular expression {exclude!r}: {exc}") from None
        self.include_hidden = include_hidden
        self.path = Path(output) if output else Path(default_bag_name())
        self.flush_interval = flush_interval
        self.queue_depth = queue_depth
        self._writer_options: dict[str, Any] = {
            "compression": compression,
            "chunk_size": chunk_size,
            "max_bag_size": max_bag_size,
            "max_bag_duration": max_bag_duration,
        }
        self._writer: BagWriter | None = None
        self._subscriptions: dict[str, GenericSubscription] = {}
        self._keys: dict[tuple[str, str], int] = {}
        self._task_group: anyio.abc.TaskGroup | None = None
        self._topic_tasks: anyio.abc.TaskGroup | None = None
        self._stopped = False
        self._summary: RecordSummary | None = None
        self.started_at = 0.0

    # -- lifecycle ---------------------------------------------------------------------------

    async def __aenter__(self) -> Recorder:
        self._writer = BagWriter(self.path, **self._writer_options)
        self.started_at = time.monotonic()
        self._task_group = anyio.create_task_group()
        await self._task_group.__aenter__()
        self._topic_tasks = anyio.create_task_group()
        await self._topic_tasks.__aenter__()
        self._task_group.start_soon(self._flush_periodically)
        await self._task_group.start(self._discover)
        return self

    async def __aexit__(self, *exc_info: Any) -> None:
        await self.stop()

    async def stop(self) -> RecordSummary:
        """Stop recording: write what is queued, finish the files, write metadata.yaml."""
        if self._summary is not None:
            return self._summary
        if self._stopped:
            raise BagError("the recorder is stopping already")
        self._stopped = True
        dropped = {topic: sub.statistics().dropped for topic, sub in self._subscriptions.items()}
        for sub in self._subscriptions.values():
            sub.close()  # their tasks write what is queued, then end
        try:
            if self._topic_tasks is not None:
                await self._topic_tasks.__aexit__(None, None, None)
        finally:
            if self._task_group is not None:
                self._task_group.cancel_scope.cancel()
                await self._task_group.__aexit__(None, None, None)
            assert self._writer is not None
            metadata = self._writer.close()
        self._summary = RecordSummary(self.path, metadata, dropped)
        return self._summary

    @property
    def summary(self) -> RecordSummary | None:
        """The summary, once stopped."""
        return self._summary

    def message_counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        assert self._writer is not None
        counts: dict[str, int] = {}
        for topic in self._writer.metadata.topics:
            counts[topic.name] = counts.get(topic.name, 0) + topic.message_count
        return counts

    @property
    def recorded_topics(self) -> list[str]:
        """Topics subscribed to so far."""
        return sorted(self._subscriptions)

    # -- discovery ---------------------------------------------------------------------------

    def _wanted(self, topic: str) -> bool:
        if self.topics is not None:
            return topic in self.topics
        if not self.include_hidden and _hidden(topic):
            return False
        return not (self._exclude is not None and self._exclude.search(topic))

    async def _discover(self, *, task_status: anyio.abc.TaskStatus[None]) -> None:
        graph = self.node.graph
        changes = graph.changes()  # before the scan, so that nothing is missed
        for topic in graph.topic_names_and_types():
            self._maybe_subscribe(topic)
        task_status.started()
        async for event in changes:
            if (
                event.kind is GraphEventKind.ENDPOINT_ADDED
                and event.endpoint is not None
                and event.endpoint.kind is EndpointKind.PUBLISHER
            ):
                self._maybe_subscribe(event.endpoint.name)

    def _maybe_subscribe(self, topic: str) -> None:
        if topic in self._subscriptions or self._stopped or not self._wanted(topic):
            return
        publishers = self.node.graph.publishers(topic)
        if not publishers:
            return
        qos = adapt_qos([p.qos for p in publishers], self.queue_depth)
        sub = self.node.create_generic_subscription(topic, qos=qos)
        self._subscriptions[topic] = sub
        assert self._topic_tasks is not None
        self._topic_tasks.start_soon(self._record_topic, sub)

    async def _learn_type(self, type_name: str) -> None:
        """Ask the graph for a type unknown here, so that the bag carries its schema."""
        from aiorobo._interface_from_graph import get_interface_from_graph

        with contextlib.suppress(InterfaceError):
            await get_interface_from_graph(self.node, type_name, timeout=LEARN_TIMEOUT)

    def _key(self, topic: str, type_name: str) -> int:
        key = self._keys.get((topic, type_name))
        if key is None:
            assert self._writer is not None
            definition, type_hash = type_definition(type_name)
            publishers = [p for p in self.node.graph.publishers(topic) if p.type_name == type_name]
            type_hash = next((p.type_hash for p in publishers if p.type_hash), type_hash)
            if not definition:
                self.node.logger.warning(
                    "recording %s: type %s is unknown here; its schema is left empty",
                    topic,
                    type_name,
                )
            key = self._writer.add_topic(
                topic,
                type_name,
                definition,
                qos_profiles=[p.qos for p in publishers],
                type_hash=type_hash,
            )
            self._keys[(topic, type_name)] = key
        return key

    async def _record_topic(self, sub: GenericSubscription) -> None:
        writer = self._writer
        assert writer is not None
        topic = sub.topic
        keys: dict[str, int] = {}
        try:
            async for raw, info in sub.with_info():
                key = keys.get(raw.type_name)
                if key is None:
                    await self._learn_type(raw.type_name)
                    key = keys[raw.type_name] = self._key(topic, raw.type_name)
                writer.write(key, raw.data, info.received_timestamp, info.source_timestamp)
        except ClosedError:
            return

    async def _flush_periodically(self) -> None:
        assert self._writer is not None
        while True:
            await anyio.sleep(self.flush_interval)
            self._writer.flush()


def record(
    node: Node,
    topics: Sequence[str] | None = None,
    output: str | Path | None = None,
    **options: Any,
) -> Recorder:
    """Record ``topics`` (None: every topic, also ones that appear later) into the bag
    directory ``output`` (default ``rosbag2_YYYY_MM_DD-HH_MM_SS``).

    Use as ``async with record(node, ...) as recorder:``; leaving the block (or
    ``await recorder.stop()``) finishes the bag and returns a :class:`RecordSummary`.
    Options: ``exclude`` (regex), ``include_hidden``, ``max_bag_size`` (bytes),
    ``max_bag_duration`` (s), ``compression`` (``"zstd"``, ``"lz4"``, ``"none"``),
    ``chunk_size``, ``flush_interval`` (s), ``queue_depth``.
    """
    return Recorder(node, topics, output, **options)
