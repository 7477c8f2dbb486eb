"""Writing a rosbag2-style MCAP bag: a directory of ``NAME_<i>.mcap`` files and metadata.yaml.

Synchronous and transport-free: the recorder feeds it CDR bytes as received; ``reindex``
feeds it recovered records. Files are split by size and/or duration like rosbag2 does, each
with the ``ros2`` profile, ``ros2msg`` schemas, ``cdr`` channels with rosbag2's channel
metadata, and a ``rosbag2`` metadata record at open and before close.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from mcap.writer import CompressionType, Writer

from aiorobo.bag._errors import BagError
from aiorobo.bag._metadata import BagMetadata, FileInfo, TopicInfo
from aiorobo.bag._qos_yaml import dump_qos_profiles
from aiorobo.qos import QoS

__all__ = ["COMPRESSIONS", "BagWriter", "default_bag_name"]

COMPRESSIONS = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
_RECORD_OVERHEAD = 31  # opcode, length, channel id, sequence, two times
MIN_BAG_SIZE = 1024  # rosbag2's minimum for MCAP splits
LIBRARY = "aiorobo"


def default_bag_name() -> str:
    """rosbag2's default bag name: ``rosbag2_YYYY_MM_DD-HH_MM_SS``."""
    return time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")


@dataclass(slots=True)
class _Topic:
    info: TopicInfo
    schema_name: str
    schema_encoding: str
    schema_data: bytes
    channel_id: int = 0  #: in the current file
    file_ids: dict[int, int] = field(default_factory=dict)


class BagWriter:
    """``BagWriter(directory, compression="zstd", chunk_size=1 MiB, max_bag_size=0,
    max_bag_duration=0.0)``; ``add_topic`` then ``write``; ``flush``; ``close`` returns the
    metadata (also written to ``directory/metadata.yaml``)."""

    def __init__(
        self,
        directory: str | Path,
        *,
        compression: str = "zstd",
        chunk_size: int = 1 << 20,
        max_bag_size: int = 0,
        max_bag_duration: float = 0.0,
        overwrite: bool = False,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise BagError(f"unknown compression {compression!r}: choose zstd, lz4 or none")
        if max_bag_size and max_bag_size < MIN_BAG_SIZE:
            raise BagError(f"--max-bag-size must be 0 or at least {MIN_BAG_SIZE} bytes")
        if max_bag_duration < 0:
            raise BagError("--max-bag-duration must be positive (seconds) or 0")
        self.directory = Path(directory)
        if self.directory.exists() and not overwrite:
            raise BagError(f"output {self.directory} already exists; choose another name with -o")
        try:
            self.directory.mkdir(parents=True, exist_ok=overwrite)
        except OSError as exc:
            raise BagError(f"cannot create the bag directory {self.directory}: {exc}") from None
        self.compression = compression
        self.chunk_size = chunk_size
        self.max_bag_size = max_bag_size
        self.max_bag_duration_ns = round(max_bag_duration * 1e9)
        self.metadata = BagMetadata(compression_format="", compression_mode="")
        self._topics: list[_Topic] = []
        self._stream: IO[bytes] | None = None
        self._writer: Writer | None = None
        self._file: FileInfo | None = None
        self._pending = 0
        self._last_tell = 0
        self._base = 0  #: the size of a file's header, metadata and channels
        self._dirty = False
        self._closed = False
        self._open_file()

    # -- topics ------------------------------------------------------------------------------

    def add_topic(
        self,
        topic: str,
        type_name: str,
        definition: str,
        *,
        encoding: str = "ros2msg",
        qos_profiles: list[QoS] | None = None,
        type_hash: str = "",
    ) -> int:
        """Register a topic (one channel per topic and type); returns the key for ``write``."""
        info = TopicInfo(
            name=topic,
            type=type_name,
            offered_qos_profiles=list(qos_profiles or []),
            type_description_hash=type_hash,
        )
        entry = _Topic(info, type_name, encoding if definition else "unknown", definition.encode())
        self._topics.append(entry)
        self.metadata.topics.append(info)
        self._register(entry)
        return len(self._topics) - 1

    def _register(self, entry: _Topic) -> None:
        assert self._writer is not None
        schema_id = self._writer.register_schema(
            entry.schema_name, entry.schema_encoding, entry.schema_data
        )
        entry.channel_id = self._writer.register_channel(
            entry.info.name,
            "cdr",
            schema_id,
            {
                "offered_qos_profiles": dump_qos_profiles(entry.info.offered_qos_profiles),
                "topic_type_hash": entry.info.type_description_hash,
            },
        )

    # -- messages ----------------------------------------------------------------------------

    def write(self, key: int, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        """Write one message of the topic ``key`` (CDR bytes as received)."""
        file = self._file
        assert file is not None and self._writer is not None
        if file.message_count and self._should_split(log_time):
            self._split()
            file = self._file
            assert file is not None and self._writer is not None
        entry = self._topics[key]
        self._writer.add_message(
            entry.channel_id,
            log_time=log_time,
            data=data,
            publish_time=log_time if publish_time is None else publish_time,
        )
        self._pending += len(data) + _RECORD_OVERHEAD
        self._dirty = True
        if not file.message_count or log_time < file.starting_time:
            end = file.starting_time + file.duration
            file.starting_time = log_time
            file.duration = max(end, log_time) - log_time if file.message_count else 0
        else:
            file.duration = max(file.duration, log_time - file.starting_time)
        file.message_count += 1
        entry.info.message_count += 1

    def _size(self) -> int:
        """Bytes of messages in the current file (its header and metadata not counted)."""
        assert self._stream is not None
        tell = self._stream.tell()
        if tell != self._last_tell:  # a chunk went out: what was pending is in it
            self._last_tell = tell
            self._pending = 0
        return tell - self._base + self._pending

    def _should_split(self, log_time: int) -> bool:
        file = self._file
        assert file is not None
        if self.max_bag_duration_ns and log_time - file.starting_time >= self.max_bag_duration_ns:
            return True
        return bool(self.max_bag_size) and self._size() >= self.max_bag_size

    def flush(self) -> None:
        """End the chunk in progress and hand everything to the OS (crash safety)."""
        if self._writer is not None and self._dirty:
            self._writer.flush()  # type: ignore[no-untyped-call]
            self._dirty = False

    # -- files -------------------------------------------------------------------------------

    def _open_file(self) -> None:
        index = len(self.metadata.files)
        name = f"{self.directory.name}_{index}.mcap"
        try:
            self._stream = open(self.directory / name, "wb")  # noqa: SIM115 (closed in _close)
        except OSError as exc:
            raise BagError(f"cannot create {self.directory / name}: {exc}") from None
        self._writer = Writer(
            self._stream,
            chunk_size=self.chunk_size,
            compression=COMPRESSIONS[self.compression],
        )
        self._writer.start(profile="ros2", library=LIBRARY)
        self._file = FileInfo(path=name)
        self.metadata.files.append(self._file)
        self._writer.add_metadata("rosbag2", {"serialized_metadata": self._refresh().serialized()})
        self._pending = 0
        self._last_tell = 0
        for entry in self._topics:
            self._register(entry)
        self._writer.flush()  # type: ignore[no-untyped-call]
        self._base = self._last_tell = self._stream.tell()

    def _close_file(self) -> None:
        writer, stream = self._writer, self._stream
        self._writer = self._stream = None
        if writer is None or stream is None:
            return
        writer.add_metadata("rosbag2", {"serialized_metadata": self._refresh().serialized()})
        writer.finish()  # type: ignore[no-untyped-call]
        stream.close()

    def _split(self) -> None:
        self._close_file()
        self._open_file()

    def split(self) -> None:
        """Start the next file now (rosbag2's ``~/split_bagfile``)."""
        if self._file is not None and self._file.message_count:
            self._split()

    def _refresh(self) -> BagMetadata:
        meta = self.metadata
        started = [f for f in meta.files if f.message_count]
        if started:
            meta.starting_time = min(f.starting_time for f in started)
            meta.duration = max(f.starting_time + f.duration for f in started) - meta.starting_time
        return meta

    def close(self) -> BagMetadata:
        """Finish the last file, write metadata.yaml, and return the metadata."""
        if not self._closed:
            self._closed = True
            self._close_file()
            self._refresh().write_yaml(self.directory)
        return self.metadata

    @property
    def closed(self) -> bool:
        """True once closed."""
        return self._closed
