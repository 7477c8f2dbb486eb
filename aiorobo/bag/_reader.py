"""Reading bags: a rosbag2 directory (with or without metadata.yaml) or a bare ``.mcap`` file.

``Bag(path)`` finds the files; :meth:`Bag.raw_messages` yields :class:`BagMessage` (CDR bytes
as stored) and :meth:`Bag.messages` ``(topic, message, log_time)`` with classes from the
shipped interfaces or built from the embedded schemas. Damaged files are read as far as they
can be; every problem is kept in :attr:`Bag.problems` and logged, never raised.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from aiorobo._errors import AioroboError
from aiorobo.bag._errors import BagError
from aiorobo.bag._metadata import METADATA_FILE, BagMetadata, read_metadata_yaml
from aiorobo.bag._qos_yaml import parse_qos_profiles
from aiorobo.bag._scan import ChannelRecord, MessageRecord, ScanReport, SchemaRecord, scan_batches
from aiorobo.qos import QoS

__all__ = ["Bag", "BagMessage", "TopicSchema", "bag_files", "read", "read_raw"]

logger = logging.getLogger("aiorobo.bag")


@dataclass(frozen=True, slots=True)
class TopicSchema:
    """What a bag says about one channel: topic, type, schema text, QoS, hash."""

    topic: str
    type_name: str
    encoding: str
    definition: str
    serialization_format: str
    qos_profiles: tuple[QoS, ...]
    type_hash: str

    @classmethod
    def of(cls, channel: ChannelRecord, schema: SchemaRecord | None) -> TopicSchema:
        """Build from an MCAP channel and its schema."""
        return cls(
            topic=channel.topic,
            type_name=schema.name if schema else "",
            encoding=schema.encoding if schema else "",
            definition=schema.data.decode("utf-8", "replace") if schema else "",
            serialization_format=channel.message_encoding,
            qos_profiles=tuple(parse_qos_profiles(channel.metadata.get("offered_qos_profiles"))),
            type_hash=channel.metadata.get("topic_type_hash", ""),
        )


@dataclass(slots=True)
class BagMessage:
    """One stored message: topic, its schema, the CDR bytes, log and publish times (ns)."""

    topic: str
    schema: TopicSchema
    data: bytes
    log_time: int
    publish_time: int

    @property
    def type_name(self) -> str:
        """The ROS type name (``std_msgs/msg/String``)."""
        return self.schema.type_name


def _file_index(path: Path) -> tuple[int, str]:
    found = re.search(r"_(\d+)\.mcap$", path.name)
    return (int(found.group(1)) if found else 0, path.name)


def bag_files(path: str | Path) -> tuple[Path, list[Path], BagMetadata | None]:
    """``(bag directory, its .mcap files in order, metadata.yaml contents or None)``."""
    root = Path(path)
    if root.is_file():
        if root.name == METADATA_FILE:
            root = root.parent
        else:
            return root.parent, [root], None
    if not root.is_dir():
        raise BagError(f"no bag at {path}: expected a bag directory or an .mcap file")
    metadata = read_metadata_yaml(root)
    if metadata is not None and metadata.files:
        files = [root / f.path for f in metadata.files]
        missing = [f.name for f in files if not f.exists()]
        if missing:
            logger.warning("bag %s: files listed in metadata.yaml are missing: %s", root, missing)
        files = [f for f in files if f.exists()]
    else:
        files = sorted(root.glob("*.mcap"), key=_file_index)
    if not files:
        raise BagError(f"no .mcap files in {root}")
    return root, files, metadata


class Bag:
    """An opened bag (directory or ``.mcap`` file). Reading never raises for damaged data:
    problems are listed in :attr:`problems` (with what could be recovered)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.directory, self.files, self.yaml_metadata = bag_files(path)
        self.reports: dict[Path, ScanReport] = {}
        self._classes: dict[tuple[str, str], type[Any]] = {}

    @property
    def problems(self) -> list[str]:
        """Every problem found so far, as ``file: problem`` lines."""
        return [f"{r.path.name}: {p}" for r in self.reports.values() for p in r.problems]

    def raw_messages(
        self,
        topics: Iterable[str] | None = None,
        start: int | None = None,
        end: int | None = None,
    ) -> Iterator[BagMessage]:
        """Stored messages in log-time order per file, optionally only ``topics`` and log times
        in ``[start, end)`` (ns since the epoch)."""
        for batch, schemas in self._batches(topics, start, end):
            for record in batch:
                schema = schemas[record.channel_id]
                if schema is not None:
                    yield BagMessage(
                        schema.topic, schema, record.data, record.log_time, record.publish_time
                    )

    def _batches(
        self, topics: Iterable[str] | None, start: int | None, end: int | None
    ) -> Iterator[tuple[list[MessageRecord], _Schemas]]:
        """The records in ``[start, end)``, a chunk at a time, each batch with the schemas of
        its file by channel (None for a topic not asked for; read once per channel and file).
        Batches, so that the readers' loops per message have no generator in between."""
        wanted = None if topics is None else set(topics)
        for path in self.files:
            report = self.reports[path] = ScanReport(path)
            schemas = _Schemas(report, wanted)
            for batch in scan_batches(report, start=start, end=end):
                if start is not None or end is not None:
                    batch = [
                        r
                        for r in batch
                        if (start is None or r.log_time >= start)
                        and (end is None or r.log_time < end)
                    ]
                yield batch, schemas
            for problem in report.problems:
                logger.warning("bag file %s: %s", path, problem)

    def message_class(self, schema: TopicSchema) -> type[Any]:
        """The class that decodes a topic: the shipped one when its hash matches, else one
        built from the embedded schema."""
        key = (schema.type_name, schema.type_hash or schema.definition)
        cls = self._classes.get(key)
        if cls is None:
            cls = self._classes[key] = _class_for(schema)
        return cls

    def messages(
        self,
        topics: Iterable[str] | None = None,
        start: int | None = None,
        end: int | None = None,
    ) -> Iterator[tuple[str, Any, int]]:
        """``(topic, message, log_time)`` decoded (see :meth:`raw_messages` for filters)."""
        from aiorobo.codec import deserializer

        current: _Schemas | None = None
        # the current file's channels: (topic, decode), or None for a topic not asked for
        decoders: dict[int, tuple[str, Callable[[bytes], Any]] | None] = {}
        for batch, schemas in self._batches(topics, start, end):
            if schemas is not current:
                current, decoders = schemas, {}
            for record in batch:
                channel_id = record.channel_id
                entry = decoders.get(channel_id)
                if entry is None:
                    if channel_id in decoders:
                        continue  # not asked for
                    schema = schemas[channel_id]
                    if schema is None:
                        decoders[channel_id] = None
                        continue
                    decode = deserializer(self.message_class(schema))
                    entry = decoders[channel_id] = (schema.topic, decode)
                yield entry[0], entry[1](record.data), record.log_time


class _Schemas(dict[int, TopicSchema | None]):
    """The schemas of one file's channels, each read when first asked for (None for a topic
    not wanted)."""

    def __init__(self, report: ScanReport, wanted: set[str] | None) -> None:
        super().__init__()
        self._report = report
        self._wanted = wanted

    def __missing__(self, channel_id: int) -> TopicSchema | None:
        channel = self._report.channels[channel_id]
        schema = None
        if self._wanted is None or channel.topic in self._wanted:
            schema = TopicSchema.of(channel, self._report.schemas.get(channel.schema_id))
        self[channel_id] = schema
        return schema


def _class_for(schema: TopicSchema) -> type[Any]:
    from aiorobo._registry import get_interface, interface_from_definition

    if schema.serialization_format != "cdr":
        raise BagError(
            f"topic {schema.topic} is stored as {schema.serialization_format!r}; "
            "only cdr can be decoded"
        )
    try:
        cls = get_interface(schema.type_name)
        if not schema.type_hash or getattr(cls, "__ros_hash__", "") == schema.type_hash:
            return cls
    except AioroboError:
        pass
    if not schema.definition or schema.encoding != "ros2msg":
        raise BagError(
            f"cannot decode {schema.topic}: type {schema.type_name!r} is unknown here and the "
            f"bag holds no ros2msg schema for it (encoding {schema.encoding!r})"
        )
    try:
        return interface_from_definition(schema.type_name, schema.definition)
    except AioroboError as exc:
        raise BagError(
            f"cannot decode {schema.topic}: its embedded schema is invalid: {exc}"
        ) from exc


def read(
    path: str | Path,
    topics: Iterable[str] | None = None,
    start: int | None = None,
    end: int | None = None,
) -> Iterator[tuple[str, Any, int]]:
    """Iterate ``(topic, message, log_time)`` of a bag (directory or .mcap file), only
    ``topics`` if given and log times in ``[start, end)`` (ns since the epoch)."""
    yield from Bag(path).messages(topics, start, end)


def read_raw(
    path: str | Path,
    topics: Iterable[str] | None = None,
    start: int | None = None,
    end: int | None = None,
) -> Iterator[BagMessage]:
    """Like :func:`read`, yielding :class:`BagMessage` (CDR bytes, schema, both times)."""
    yield from Bag(path).raw_messages(topics, start, end)
