"""The 33-byte attachment on every sample, query and reply (pure).

Bytes 0-7 sequence number (int64 LE), 8-15 source timestamp (int64 LE, ns since the epoch),
16 the length 0x10, 17-32 the GID: zenoh-ext's serialization of ``(int64, int64, bytes[16])``.
"""

from __future__ import annotations

import struct

__all__ = ["ATTACHMENT_SIZE", "AttachmentError", "pack_attachment", "unpack_attachment"]

ATTACHMENT_SIZE = 33
_LAYOUT = struct.Struct("<qqB16s")


class AttachmentError(ValueError):
    """An attachment that is missing or not in rmw_zenoh's format."""


def pack_attachment(sequence_number: int, source_timestamp: int, gid: bytes) -> bytes:
    """The attachment bytes."""
    return _LAYOUT.pack(sequence_number, source_timestamp, 16, gid)


def unpack_attachment(data: bytes | None) -> tuple[int, int, bytes]:
    """``(sequence_number, source_timestamp, gid)``; raises AttachmentError when malformed."""
    if data is None:
        raise AttachmentError("the sample has no attachment")
    if len(data) != ATTACHMENT_SIZE:
        raise AttachmentError(f"the attachment has {len(data)} bytes, not {ATTACHMENT_SIZE}")
    seq, stamp, length, gid = _LAYOUT.unpack(data)
    if length != 16:
        raise AttachmentError(f"the attachment's GID length is {length}, not 16")
    if seq < 0 or stamp < 0:
        raise AttachmentError("the attachment has a negative sequence number or timestamp")
    return seq, stamp, gid
