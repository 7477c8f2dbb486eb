"""Reading bags: a rosbag2 directory (with or without metadata.yaml) or a bare ``.mcap`` file.

``Bag(path)`` finds the files; :meth:`Bag.raw_messages` yields :class:`BagMessage` (CDR bytes
as stored) and :meth:`Bag.messages` ``(topic, message, log_time)`` with classes from the
shipped interfaces or built from the embedded schemas. Damaged files are read as far as they
can be; every problem is kept in :attr:`Bag.problems` and logged, never raised.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from aiorobo._errors import AioroboError
from aiorobo.bag._errors import BagError
from aiorobo.bag._metadata import METADATA_FILE, BagMetadata, read_metadata_yaml
from aiorobo.bag._qos_yaml import parse_qos_profiles
from aiorobo.bag._scan import ChannelRecord, MessageRecord, ScanReport, SchemaRecord, scan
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
        for record, schema in self._records(topics, start, end):
            yield BagMessage(
                schema.topic, schema, record.data, record.log_time, record.publish_time
            )

    def _records(
        self, topics: Iterable[str] | None, start: int | None, end: int | None
    ) -> Iterator[tuple[MessageRecord, TopicSchema]]:
        """The records wanted, each with its topic's schema (read once per channel and file)."""
        wanted = None if topics is None else set(topics)
        for path in self.files:
            # per channel: its schema, or None for a topic not asked for
            schemas: dict[int, TopicSchema | None] = {}
            report = self.reports[path] = ScanReport(path)
            for record in scan(report, start=start, end=end):
                log_time = record.log_time
                if (start is not None and log_time < start) or (
                    end is not None and log_time >= end
                ):
                    continue
                channel_id = record.channel_id
                if channel_id in schemas:
                    schema = schemas[channel_id]
                else:
                    schema = schemas[channel_id] = self._schema_of(report, channel_id, wanted)
                if schema is not None:
                    yield record, schema
            for problem in report.problems:
                logger.warning("bag file %s: %s", path, problem)

    @staticmethod
    def _schema_of(
        report: ScanReport, channel_id: int, wanted: set[str] | None
    ) -> TopicSchema | None:
        channel = report.channels[channel_id]
        if wanted is not None and channel.topic not in wanted:
            return None
        return TopicSchema.of(channel, report.schemas.get(channel.schema_id))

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
        from aiorobo.codec import deserialize

        # per schema (kept alive here, so that its id names it): its class
        classes: dict[int, tuple[TopicSchema, type[Any]]] = {}
        for record, schema in self._records(topics, start, end):
            known = classes.get(id(schema))
            if known is None:
                known = classes[id(schema)] = (schema, self.message_class(schema))
            yield schema.topic, deserialize(record.data, known[1]), record.log_time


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
