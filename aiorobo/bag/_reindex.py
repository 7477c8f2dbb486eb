"""``aiorobo bag reindex``: make a bag whole again after a crash.

Every file without a proper summary (a killed recorder) or with damaged parts is rewritten
from what can be recovered (schemas, channels and every readable message, in order, with a
summary and indexes); then ``metadata.yaml`` is rebuilt from the files, as ``ros2 bag
reindex`` does.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from mcap.writer import Writer

from aiorobo.bag._info import BagInfo, info
from aiorobo.bag._reader import Bag
from aiorobo.bag._scan import ScanReport, scan
from aiorobo.bag._writer import COMPRESSIONS, LIBRARY

__all__ = ["ReindexReport", "reindex", "rewrite_file"]


@dataclass(slots=True)
class ReindexReport:
    """What reindexing did: files rewritten (with messages recovered), problems found, and
    the bag's info afterwards."""

    rewritten: dict[str, int] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    info: BagInfo | None = None

    def __str__(self) -> str:
        lines = [
            f"rewrote {name}: {count} messages recovered" for name, count in self.rewritten.items()
        ]
        lines += [f"problem: {p}" for p in self.problems]
        if not self.rewritten:
            lines.append("every file was complete; metadata.yaml rebuilt")
        return "\n".join(lines)


def rewrite_file(path: Path, compression: str = "zstd", keep_original: bool = False) -> ScanReport:
    """Rewrite ``path`` from what a scan recovers; returns the scan's report."""
    report = ScanReport(path)
    tmp = path.with_name(path.name + ".reindex.tmp")
    with open(tmp, "wb") as out:
        writer = Writer(out, compression=COMPRESSIONS[compression])
        writer.start(profile="ros2", library=LIBRARY)
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        count = 0
        for record in scan(report):
            new_channel = channel_ids.get(record.channel_id)
            if new_channel is None:
                channel = report.channels[record.channel_id]
                schema_id = 0
                schema = report.schemas.get(channel.schema_id)
                if schema is not None:
                    schema_id = schema_ids.get(schema.id, 0)
                    if not schema_id:
                        schema_id = schema_ids[schema.id] = writer.register_schema(
                            schema.name, schema.encoding, schema.data
                        )
                new_channel = channel_ids[record.channel_id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schema_id, channel.metadata
                )
            writer.add_message(
                new_channel, record.log_time, record.data, record.publish_time, record.sequence
            )
            count += 1
        for name, values in report.metadata[-1:]:
            writer.add_metadata(name, values)
        writer.finish()  # type: ignore[no-untyped-call]
    if keep_original:
        os.replace(path, path.with_name(path.name + ".damaged"))
    os.replace(tmp, path)
    report.messages = count
    return report


def _needs_rewrite(path: Path) -> bool:
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            if make_reader(f).get_summary() is None:
                return True
    except Exception:
        return True
    report = ScanReport(path)
    for _ in scan(report):
        pass
    return bool(report.problems or report.lost_messages)


def reindex(path: str | Path, *, keep_original: bool = False) -> ReindexReport:
    """Recover a bag: rewrite its unfinished or damaged files, then rebuild metadata.yaml
    (when ``path`` is a bag directory). Never raises for damaged data."""
    bag = Bag(path)
    result = ReindexReport()
    for file in bag.files:
        if _needs_rewrite(file):
            report = rewrite_file(file, keep_original=keep_original)
            result.rewritten[file.name] = report.messages
            result.problems += [f"{file.name}: {p}" for p in report.problems]
    result.info = info(path)
    if bag.directory.is_dir() and Path(path).is_dir():
        metadata = result.info.metadata
        if bag.yaml_metadata is not None:
            metadata.ros_distro = bag.yaml_metadata.ros_distro or metadata.ros_distro
        metadata.ros_distro = metadata.ros_distro or "jazzy"
        metadata.write_yaml(bag.directory)
    return result
