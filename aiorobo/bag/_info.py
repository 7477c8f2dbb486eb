"""``aiorobo bag info``: what ``ros2 bag info`` shows, computed from the files themselves.

Properly closed files are summarized from their MCAP summary (statistics) without reading the
data; files without a summary (a killed recorder) or damaged ones are scanned, and what could
be recovered is reported along with the problems.
"""

from __future__ import annotations

import datetime
from dataclasses import dataclass, field
from pathlib import Path

from aiorobo.bag._metadata import BagMetadata, FileInfo, TopicInfo
from aiorobo.bag._reader import Bag, TopicSchema
from aiorobo.bag._scan import ChannelRecord, ScanReport, SchemaRecord, scan

__all__ = ["BagInfo", "format_info", "info"]

_LABEL = 19


@dataclass(slots=True)
class BagInfo:
    """A bag's metadata as found in its files, their total size, and any problems."""

    path: Path
    metadata: BagMetadata
    size: int
    problems: list[str] = field(default_factory=list)
    incomplete_files: list[str] = field(default_factory=list)
    #: the schema of each ``(topic, type)``, from the first file that declares it
    schemas: dict[tuple[str, str], TopicSchema] = field(default_factory=dict)

    def __str__(self) -> str:
        return format_info(self)


_Topics = dict[tuple[str, str], tuple[TopicInfo, TopicSchema]]


def _from_summary(path: Path, topics: _Topics) -> FileInfo | None:
    """Count a properly closed file from its summary; None if it has no usable summary."""
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
    except Exception:
        return None
    if summary is None or summary.statistics is None:
        return None
    stats = summary.statistics
    for channel_id, channel in summary.channels.items():
        schema = summary.schemas.get(channel.schema_id)
        record = ChannelRecord(
            channel.id, channel.schema_id, channel.topic, channel.message_encoding, channel.metadata
        )
        schema_record = (
            SchemaRecord(schema.id, schema.name, schema.encoding, schema.data) if schema else None
        )
        count = stats.channel_message_counts.get(channel_id, 0)
        _count(topics, TopicSchema.of(record, schema_record), count)
    count = stats.message_count
    start = stats.message_start_time if count else 0
    return FileInfo(path.name, start, (stats.message_end_time - start) if count else 0, count)


def _count(topics: _Topics, schema: TopicSchema, n: int) -> None:
    key = (schema.topic, schema.type_name)
    entry = topics.get(key)
    if entry is None:
        topic = TopicInfo(
            schema.topic,
            schema.type_name,
            schema.serialization_format,
            list(schema.qos_profiles),
            schema.type_hash,
        )
        entry = topics[key] = (topic, schema)
    entry[0].message_count += n


def _from_scan(report: ScanReport, topics: _Topics) -> FileInfo:
    counts: dict[int, int] = {}
    first = last = None
    for record in scan(report):
        counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
        first = record.log_time if first is None else min(first, record.log_time)
        last = record.log_time if last is None else max(last, record.log_time)
    for channel_id, channel in report.channels.items():
        schema = TopicSchema.of(channel, report.schemas.get(channel.schema_id))
        _count(topics, schema, counts.get(channel_id, 0))
    total = sum(counts.values())
    return FileInfo(report.path.name, first or 0, (last or 0) - (first or 0), total)


def info(path: str | Path) -> BagInfo:
    """Summarize a bag directory or ``.mcap`` file (never raises for damaged files)."""
    bag = Bag(path)
    topics: _Topics = {}
    files: list[FileInfo] = []
    problems: list[str] = []
    incomplete: list[str] = []
    for file in bag.files:
        summarized = _from_summary(file, topics)
        if summarized is None:
            report = ScanReport(file)
            summarized = _from_scan(report, topics)
            incomplete.append(file.name)
            problems.extend(f"{file.name}: {p}" for p in report.problems)
            if report.lost_messages:
                problems.append(
                    f"{file.name}: {report.lost_messages} messages of unknown channels skipped"
                )
        files.append(summarized)
    started = [f for f in files if f.message_count]
    start = min((f.starting_time for f in started), default=0)
    end = max((f.starting_time + f.duration for f in started), default=0)
    yaml_meta = bag.yaml_metadata
    metadata = BagMetadata(
        topics=[topic for topic, _ in topics.values()],
        files=files,
        starting_time=start,
        duration=end - start,
        ros_distro=yaml_meta.ros_distro if yaml_meta else "",
    )
    size = sum(f.stat().st_size for f in bag.files)
    schemas = {key: schema for key, (_, schema) in topics.items()}
    return BagInfo(Path(path), metadata, size, problems, incomplete, schemas)


def _size(n: int) -> str:
    if n < 1024:
        return f"{n} B"
    if n < 1024 * 1024:
        return f"{n / 1024:.1f} KiB"
    if n < 1024**3:
        return f"{n / 1024 / 1024:.1f} MiB"
    return f"{n / 1024**3:.1f} GiB"


def _time(ns: int) -> str:
    sec, nsec = divmod(ns, 1_000_000_000)
    stamp = datetime.datetime.fromtimestamp(sec).strftime("%b %d %Y %H:%M:%S")
    return f"{stamp}.{nsec:09d} ({sec}.{nsec:09d})"


def _rows(label: str, values: list[str]) -> list[str]:
    if not values:
        return [f"{label:<{_LABEL}}"]
    head = f"{label:<{_LABEL}}{values[0]}"
    return [head] + [" " * _LABEL + v for v in values[1:]]


def format_info(bag: BagInfo) -> str:
    """The text ``ros2 bag info`` prints (labels padded to column 19)."""
    meta = bag.metadata
    duration = meta.duration
    lines = [""]
    lines += _rows("Files:", [f.path for f in meta.files])
    lines.append(f"{'Bag size:':<{_LABEL}}{_size(bag.size)}")
    lines.append(f"{'Storage id:':<{_LABEL}}{meta.storage_identifier}")
    lines.append(f"{'ROS Distro:':<{_LABEL}}{meta.ros_distro or 'unknown'}")
    lines.append(f"{'Duration:':<{_LABEL}}{duration // 10**9}.{duration % 10**9:09d}s")
    lines.append(f"{'Start:':<{_LABEL}}{_time(meta.starting_time)}")
    lines.append(f"{'End:':<{_LABEL}}{_time(meta.end_time)}")
    lines.append(f"{'Messages:':<{_LABEL}}{meta.message_count}")
    rows = [
        f"Topic: {t.name} | Type: {t.type} | Count: {t.message_count} | "
        f"Serialization Format: {t.serialization_format}"
        for t in sorted(meta.topics, key=lambda t: t.name)
    ]
    lines += _rows("Topic information:", rows)
    if bag.incomplete_files:
        lines.append("")
        lines.append(
            "Recovered from files with no summary (not closed properly): "
            + ", ".join(bag.incomplete_files)
            + "; `aiorobo bag reindex` rewrites them"
        )
    for problem in bag.problems:
        lines.append(f"Warning: {problem}")
    return "\n".join(lines)
