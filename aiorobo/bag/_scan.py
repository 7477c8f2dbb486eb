"""A damage-tolerant sequential reader of MCAP files (used for every read, and for recovery).

It walks the records of a file in order: schemas, channels and messages (inside chunks or
not), skipping chunks outside a time range without decompressing them. A truncated file ends
the walk with a note; a corrupted chunk (bad compression, CRC or framing) is skipped with a
note; lost framing is re-synchronized at the next plausible chunk. It never raises for
damage: every problem becomes a line of :attr:`ScanReport.problems`.
"""

from __future__ import annotations

import mmap
import operator
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aiorobo.bag._errors import BagError

__all__ = [
    "MAGIC",
    "ChannelRecord",
    "MessageRecord",
    "ScanReport",
    "SchemaRecord",
    "scan",
    "scan_all",
    "scan_batches",
]

MAGIC = b"\x89MCAP0\r\n"
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
_METADATA, _DATA_END = 0x0C, 0x0F
_KNOWN_OPCODES = set(range(0x01, 0x10))
_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_RECORD = struct.Struct("<BQ")
#: a record's opcode and length, then a message record's channel, sequence and times
_MESSAGE_RECORD = struct.Struct("<BQHIQQ")
_CHUNK_HEAD = struct.Struct("<QQQI")
_LOG_TIME = operator.attrgetter("log_time")


@dataclass(frozen=True, slots=True)
class SchemaRecord:
    """An MCAP schema: id, name (the ROS type), encoding (``ros2msg``...) and its text."""

    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True, slots=True)
class ChannelRecord:
    """An MCAP channel: id, topic, schema id, message encoding and metadata."""

    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]


@dataclass(slots=True)
class MessageRecord:
    """One message as stored: channel id, times (ns) and the payload bytes."""

    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: bytes


@dataclass(slots=True)
class ScanReport:
    """What a walk found: schemas, channels, metadata records, completeness and problems."""

    path: Path
    schemas: dict[int, SchemaRecord] = field(default_factory=dict)
    channels: dict[int, ChannelRecord] = field(default_factory=dict)
    metadata: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    complete: bool = False  #: the file ends with a footer (it was closed properly)
    messages: int = 0  #: messages found (before any filtering)
    lost_messages: int = 0  #: messages of unknown channels
    size: int = 0


class _Cursor:
    """Reads little-endian fields from a buffer; raises ValueError past its end."""

    __slots__ = ("buf", "end", "pos")

    def __init__(self, buf: Any, pos: int, end: int) -> None:
        self.buf, self.pos, self.end = buf, pos, end

    def take(self, n: int) -> bytes:
        if n < 0 or self.pos + n > self.end:
            raise ValueError("a field runs past the end of its record")
        data = bytes(self.buf[self.pos : self.pos + n])
        self.pos += n
        return data

    def u16(self) -> int:
        return int(_U16.unpack(self.take(2))[0])

    def u32(self) -> int:
        return int(_U32.unpack(self.take(4))[0])

    def string(self) -> str:
        return self.take(self.u32()).decode("utf-8")


def _schema(c: _Cursor) -> SchemaRecord:
    schema_id = c.u16()
    name, encoding = c.string(), c.string()
    return SchemaRecord(schema_id, name, encoding, c.take(c.u32()))


def _channel(c: _Cursor) -> ChannelRecord:
    channel_id, schema_id = c.u16(), c.u16()
    topic, encoding = c.string(), c.string()
    end = c.pos + c.u32()
    metadata: dict[str, str] = {}
    while c.pos < end:
        key = c.string()
        metadata[key] = c.string()
    return ChannelRecord(channel_id, schema_id, topic, encoding, metadata)


def _metadata(c: _Cursor) -> tuple[str, dict[str, str]]:
    name = c.string()
    end = c.pos + c.u32()
    values: dict[str, str] = {}
    while c.pos < end:
        key = c.string()
        values[key] = c.string()
    return name, values


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard

        return bytes(zstandard.ZstdDecompressor().decompress(data, max_output_size=size))
    if compression == "lz4":
        import lz4.frame  # type: ignore[import-untyped]

        return bytes(lz4.frame.decompress(data))
    raise ValueError(f"unsupported chunk compression {compression!r}")


class _Walker:
    def __init__(self, buf: Any, report: ScanReport, start: int | None, end: int | None) -> None:
        self.buf = buf
        self.size = len(buf)
        self.report = report
        self.start = start
        self.end = end

    def records(self, buf: Any, pos: int, end: int, out: list[MessageRecord]) -> int:
        """Handle the records in ``buf[pos:end]``; return where parsing stopped."""
        record, message, append = _RECORD.unpack_from, _MESSAGE_RECORD.unpack_from, out.append
        while pos + 9 <= end:
            if pos + 31 <= end:  # read as a message record (the common one) at once
                opcode, length, channel_id, sequence, log_time, publish_time = message(buf, pos)
            else:
                opcode, length = record(buf, pos)
            body = pos + 9
            if body + length > end:
                return pos
            if opcode == _MESSAGE:  # the common record: no cursor
                if length < 22:
                    raise ValueError("a field runs past the end of its record")
                append(
                    MessageRecord(
                        channel_id, sequence, log_time, publish_time, buf[body + 22 : body + length]
                    )
                )
            elif opcode == _SCHEMA:
                schema = _schema(_Cursor(buf, body, body + length))
                self.report.schemas.setdefault(schema.id, schema)
            elif opcode == _CHANNEL:
                channel = _channel(_Cursor(buf, body, body + length))
                self.report.channels.setdefault(channel.id, channel)
            elif opcode == _METADATA:
                self.report.metadata.append(_metadata(_Cursor(buf, body, body + length)))
            pos = body + length
        return pos

    def chunk(self, pos: int, length: int, out: list[MessageRecord]) -> None:
        body = pos + 9
        start_time, end_time, size, crc = _CHUNK_HEAD.unpack_from(self.buf, body)
        c = _Cursor(self.buf, body + _CHUNK_HEAD.size, body + length)
        compression = c.string()
        data_length = _U64.unpack(c.take(8))[0]
        if c.pos + data_length > body + length:
            raise ValueError("its data runs past the end of the record")
        if self.start is not None and end_time < self.start:
            return
        if self.end is not None and start_time >= self.end:
            return
        data = _decompress(compression, bytes(self.buf[c.pos : c.pos + data_length]), size)
        if len(data) != size:
            raise ValueError(f"it decompressed to {len(data)} bytes instead of {size}")
        if crc and zlib.crc32(data) != crc:
            raise ValueError("its CRC does not match")
        found: list[MessageRecord] = []
        if self.records(data, 0, len(data), found) != len(data):
            raise ValueError("its records are cut short")
        found.sort(key=_LOG_TIME)
        out.extend(found)

    def resync(self, pos: int) -> int | None:
        """The offset of the next plausible chunk record after ``pos``, if any."""
        buf = self.buf
        while True:
            pos = buf.find(b"\x06", pos + 1)
            if pos < 0 or pos + 9 + _CHUNK_HEAD.size + 12 > self.size:
                return None
            length = _RECORD.unpack_from(buf, pos)[1]
            body = pos + 9
            if body + length > self.size:
                continue
            try:
                c = _Cursor(buf, body + _CHUNK_HEAD.size, body + length)
                compression = c.string()
                data_length = _U64.unpack(c.take(8))[0]
            except (ValueError, UnicodeDecodeError):
                continue
            if compression in ("", "zstd", "lz4") and c.pos + data_length == body + length:
                return pos


def scan(
    report: ScanReport, *, start: int | None = None, end: int | None = None
) -> Iterator[MessageRecord]:
    """Walk the MCAP file ``report.path``, yielding each message of a known channel in file
    order (within a chunk, sorted by log time) and filling ``report`` as it goes.
    ``start``/``end`` (ns, half open) skip chunks outside the range (messages themselves are
    not filtered here). Raises BagError only if it is not an MCAP file at all."""
    for batch in scan_batches(report, start=start, end=end):
        yield from batch


def scan_batches(
    report: ScanReport, *, start: int | None = None, end: int | None = None
) -> Iterator[list[MessageRecord]]:
    """:func:`scan`, a list at a time: the messages of each chunk (or of each record outside
    chunks), for readers whose loop per message is the hot path."""
    path = report.path
    try:
        f = open(path, "rb")  # noqa: SIM115 (closed below, also when the caller stops early)
    except OSError as exc:
        raise BagError(f"cannot read {path}: {exc}") from None
    with f:
        size = report.size = f.seek(0, 2)
        if size < len(MAGIC) or _read_magic(f) != MAGIC:
            raise BagError(f"{path} is not an MCAP file (no MCAP magic at its start)")
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as buf:
            walker = _Walker(buf, report, start, end)
            for batch in _walk(walker):
                yield batch
                del batch


def scan_all(path: str | Path) -> tuple[ScanReport, list[MessageRecord]]:
    """Every message of a file and the report (for small files, tests and recovery)."""
    report = ScanReport(Path(path))
    return report, list(scan(report))


def _read_magic(f: Any) -> bytes:
    f.seek(0)
    return bytes(f.read(len(MAGIC)))


def _walk(w: _Walker) -> Iterator[list[MessageRecord]]:
    report, buf, size = w.report, w.buf, w.size
    pos = len(MAGIC)
    while True:
        if pos + 9 > size:
            if pos < size or not report.complete:
                report.problems.append(
                    f"truncated at byte {size}: the file ends inside a record "
                    "(the recorder did not finish it)"
                    if pos < size
                    else "no footer: the recorder did not finish this file"
                )
            return
        opcode, length = _RECORD.unpack_from(buf, pos)
        if (opcode not in _KNOWN_OPCODES and opcode < 0x80) or pos + 9 + length > size:
            if opcode in _KNOWN_OPCODES and pos + 9 + length > size:
                report.problems.append(
                    f"truncated at byte {size}: a record at byte {pos} needs {length} bytes "
                    "more than the file has (the recorder did not finish it)"
                )
                return
            found = w.resync(pos)
            report.problems.append(
                f"corrupted data at byte {pos}"
                + (f"; resumed at byte {found}" if found is not None else "; nothing after it")
            )
            if found is None:
                return
            pos = found
            continue
        out: list[MessageRecord] = []
        try:
            if opcode == _CHUNK:
                w.chunk(pos, length, out)
            elif opcode == _FOOTER:
                report.complete = True
                return
            elif opcode in (_MESSAGE, _SCHEMA, _CHANNEL, _METADATA):
                w.records(buf, pos, pos + 9 + length, out)
        except Exception as exc:  # any damage inside a record: note it, skip the record
            kind = "chunk" if opcode == _CHUNK else "record"
            report.problems.append(f"corrupted {kind} at byte {pos} skipped: {exc}")
            out = []
        report.messages += len(out)
        known = [m for m in out if m.channel_id in report.channels]
        report.lost_messages += len(out) - len(known)
        pos += 9 + length
        if known:
            yield known
