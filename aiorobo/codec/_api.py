"""``serialize`` and ``deserialize``: classic CDR (XCDR1, PLAIN_CDR) as ROS 2 Jazzy writes it.

Output always starts with the little-endian header ``00 01 00 00`` and has no end padding.
Input may be little or big endian (representation ids ``00 01`` / ``00 00``); the options
bytes must be ``00 0p`` with ``p <= 3`` (XTypes' end-padding count), and at most 3 bytes may
follow the message. Decoding rules worth knowing:

- a bool byte other than 0 or 1 is rejected (as Fast-CDR does);
- a string length of 0 reads as ``""``; otherwise the last counted byte must be the NUL;
- bounds of bounded strings (in characters) and arrays are enforced on both sides;
- numeric arrays are zero-copy read-only views of ``data`` unless the view would be misaligned
  in memory or the input is big endian (then they are copies in native order).

Every failure to decode raises :class:`aiorobo.DecodeError` naming the field; a message that
cannot be written (validation bypassed) raises :class:`EncodeError`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from aiorobo._errors import DecodeError

from ._checked import CheckedReader, encode_checked
from ._gen_decode import build_decoder
from ._gen_encode import build_encoder
from ._plan import MessagePlan, plan_for

__all__ = ["decoder_source", "deserialize", "deserializer", "encoder_source", "serialize"]

M = TypeVar("M")

_LE_HEADER = b"\x00\x01\x00\x00"
_PLANS: dict[type, MessagePlan] = {}
_ENCODERS: dict[type, Callable[[Any], bytes]] = {}
_DECODERS: dict[type, Callable[[Any], Any]] = {}
_VIEW_DECODERS: dict[type, Callable[[Any], Any]] = {}
_SOURCES: dict[tuple[type, str], str] = {}


def _plan(cls: type) -> MessagePlan:
    plan = _PLANS.get(cls)
    if plan is None:
        if not hasattr(cls, "__ros_spec__"):
            raise TypeError(f"{cls!r} is not a message class")
        plan = _PLANS[cls] = plan_for(cls)
    return plan


def _encoder(cls: type) -> Callable[[Any], bytes]:
    func, source = build_encoder(_plan(cls))
    _SOURCES[cls, "encode"] = source
    _ENCODERS[cls] = func
    return func


def _decoder(cls: type, *, view: bool) -> Callable[[Any], Any]:
    func, source = build_decoder(_plan(cls), view=view)
    _SOURCES[cls, "decode_view" if view else "decode"] = source
    (_VIEW_DECODERS if view else _DECODERS)[cls] = func
    return func


def serialize(msg: Any) -> bytes:
    """The CDR bytes of ``msg`` (4-byte little-endian header, then the body; no end padding).

    Raises :class:`EncodeError` (naming the field) when a value cannot be written, which only
    happens when validation was bypassed: an array past its bound, an out-of-range integer...
    """
    cls = type(msg)
    enc = _ENCODERS.get(cls) or _encoder(cls)
    try:
        return enc(msg)
    except Exception:
        return encode_checked(_PLANS[cls], msg)


def _endianness(head: bytes | bytearray | memoryview) -> bool:
    """Check a (non-default) encapsulation header; return True for little endian."""
    if len(head) < 4:
        raise DecodeError(f"{len(head)} bytes: shorter than the 4-byte CDR header", offset=0)
    rep = bytes(head[:2])
    if rep not in (b"\x00\x00", b"\x00\x01"):
        raise DecodeError(
            f"unsupported encapsulation {rep.hex(' ')} (only CDR_BE 00 00 / CDR_LE 00 01)",
            offset=0,
        )
    if head[2] != 0 or head[3] > 3:
        raise DecodeError(
            f"unsupported encapsulation options {bytes(head[2:4]).hex(' ')}", offset=2
        )
    return rep == b"\x00\x01"


def deserialize(data: bytes | bytearray | memoryview, cls: type[M]) -> M:
    """Decode CDR ``data`` (header included) as a sealed message of class ``cls``.

    Numeric arrays in the result are read-only views of ``data`` where alignment allows (so
    a ``bytearray`` must not be changed while the message is in use). Raises
    :class:`aiorobo.DecodeError` with the field path and byte offset for any bad input.
    """
    if type(data) is memoryview:
        if data.format != "B" or data.ndim != 1:
            data = data.cast("B") if data.c_contiguous else memoryview(bytes(data))
        table = _VIEW_DECODERS
    elif type(data) is bytes or type(data) is bytearray:
        table = _DECODERS
    else:
        data = memoryview(data).cast("B")
        table = _VIEW_DECODERS
    little = data[:4] == _LE_HEADER or _endianness(data[:4])
    if little:
        dec = table.get(cls) or _decoder(cls, view=table is _VIEW_DECODERS)
        try:
            result: M = dec(data)
            return result
        except Exception:
            pass
    reader = CheckedReader(data, little=little)
    msg = reader.message(_plan(cls))
    reader.finish()
    msg._seal()
    return msg  # type: ignore[no-any-return]


def deserializer(cls: type[M]) -> Callable[[bytes | bytearray | memoryview], M]:
    """``deserialize(data, cls)`` as a function of ``data`` alone, for a loop over many
    messages of one class (a bag's topic): the same results and errors, with the class's
    compiled decoder looked up once instead of per message."""
    fast = _DECODERS.get(cls) or _decoder(cls, view=False)

    def deserialize_one(data: bytes | bytearray | memoryview) -> M:
        if type(data) is bytes and data[:4] == _LE_HEADER:
            try:
                result: M = fast(data)
                return result
            except Exception:
                pass  # deserialize() says what is wrong
        return deserialize(data, cls)

    return deserialize_one


def encoder_source(cls: type) -> str:
    """The generated encoder source of ``cls`` (for debugging and tests)."""
    if cls not in _ENCODERS:
        _encoder(cls)
    return _SOURCES[cls, "encode"]


def decoder_source(cls: type, *, view: bool = False) -> str:
    """The generated decoder source of ``cls`` (for debugging and tests)."""
    key = (cls, "decode_view" if view else "decode")
    if key not in _SOURCES:
        _decoder(cls, view=view)
    return _SOURCES[key]
