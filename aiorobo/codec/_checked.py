"""Interpreted CDR coders that check everything and name the failing field.

These are the slow, general paths: the generated coders fall back to them when anything looks
wrong (to produce a precise error, or to accept lenient values such as lists), and big-endian
input is always decoded here. Alignment is measured from the byte after the 4-byte header.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np

from aiorobo._errors import DecodeError
from aiorobo.idl._spec import ArrayKind

from ._errors import EncodeError
from ._float32 import float32_bits, float32_from_bits
from ._plan import FieldPlan, Kind, MessagePlan, Primitive

__all__ = ["CheckedReader", "encode_checked"]

_ORIGIN = 4  # alignment origin: the byte after the encapsulation header
_LE_HEADER = b"\x00\x01\x00\x00"


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


class CheckedReader:
    """Decodes one message from ``buf`` (header already checked), checking every byte."""

    def __init__(self, buf: bytes | bytearray | memoryview, *, little: bool) -> None:
        self.buf = buf
        self.end = len(buf)
        self.pos = _ORIGIN
        self.little = little
        self.order = "<" if little else ">"
        self._u32 = struct.Struct(self.order + "I")

    # -- low level -------------------------------------------------------------------------
    def fail(self, reason: str, path: str) -> DecodeError:
        """A DecodeError at the current offset."""
        return DecodeError(reason, field_path=path, offset=self.pos)

    def align(self, size: int) -> None:
        """Skip the padding before an item of alignment ``size``."""
        self.pos += -(self.pos - _ORIGIN) % size

    def need(self, size: int, path: str) -> int:
        """Reserve ``size`` bytes; return their offset."""
        left = self.end - self.pos
        if size > left:
            raise self.fail(f"truncated: {size} bytes needed, {max(left, 0)} left", path)
        at = self.pos
        self.pos += size
        return at

    def count(self, path: str) -> int:
        """Read a uint32 count or length."""
        self.align(4)
        at = self.need(4, path)
        value: int = self._u32.unpack_from(self.buf, at)[0]
        return value

    # -- fields ----------------------------------------------------------------------------
    def message(self, plan: MessagePlan, path: str = "") -> Any:
        """Decode one (nested) message of ``plan``."""
        if plan.empty:
            self.need(1, path or "structure_needs_at_least_one_member")
            return plan.constructor({})
        values: dict[str, object] = {}
        for fld in plan.fields:
            values[fld.name] = self.field(fld, _join(path, fld.name))
        return plan.constructor(values)

    def field(self, fld: FieldPlan, path: str) -> object:
        """Decode the value of one field."""
        if fld.array is ArrayKind.SCALAR:
            return self.element(fld, path)
        if fld.array is ArrayKind.FIXED:
            assert fld.array_size is not None
            n = fld.array_size
        else:
            n = self.count(path)
            if fld.array is ArrayKind.BOUNDED and fld.array_size is not None and n > fld.array_size:
                raise self.fail(f"{n} elements exceed the bound {fld.array_size}", path)
        if n * fld.element_min_size() > self.end - self.pos:
            raise self.fail(f"count {n} runs past the end of the data", path)
        if fld.kind is Kind.PRIMITIVE:
            assert fld.prim is not None
            return self.prim_array(fld.prim, n, path)
        return [self.element(fld, f"{path}[{i}]") for i in range(n)]

    def element(self, fld: FieldPlan, path: str) -> object:
        """Decode one element (or the scalar value) of a field."""
        if fld.kind is Kind.PRIMITIVE:
            assert fld.prim is not None
            return self.prim(fld.prim, path)
        if fld.kind is Kind.STRING:
            return self.string(fld.string_bound, path)
        if fld.kind is Kind.WSTRING:
            return self.wstring(fld.string_bound, path)
        assert fld.nested is not None
        return self.message(fld.nested, path)

    def prim(self, prim: Primitive, path: str) -> object:
        """Decode one primitive value."""
        self.align(prim.size)
        at = self.need(prim.size, path)
        if prim.name == "bool":
            raw = self.buf[at]
            if raw > 1:
                raise DecodeError(f"bool byte is {raw}, not 0 or 1", field_path=path, offset=at)
            return raw == 1
        if prim.name == "byte":
            return bytes(self.buf[at : at + 1])
        if prim.name == "float32":
            return float32_from_bits(struct.unpack_from(self.order + "I", self.buf, at)[0])
        value: object = struct.unpack_from(self.order + prim.code, self.buf, at)[0]
        return value

    def prim_array(self, prim: Primitive, n: int, path: str) -> np.ndarray[Any, Any]:
        """Decode ``n`` primitives as a 1-D array (a view when possible)."""
        if n:
            self.align(prim.size)
        at = self.need(n * prim.size, path)
        dtype = prim.dtype if self.little else prim.dtype.newbyteorder(">")
        arr: np.ndarray[Any, Any] = np.frombuffer(self.buf, dtype, n, at)
        if prim.name == "bool":
            raw = arr.view(np.uint8)
            if n and int(raw.max()) > 1:
                bad = int(np.argmax(raw > 1))
                raise DecodeError(
                    f"bool byte is {int(raw[bad])}, not 0 or 1",
                    field_path=f"{path}[{bad}]",
                    offset=at + bad,
                )
        if not self.little and prim.size > 1:
            return arr.astype(prim.dtype)
        if not arr.flags.aligned:
            return arr.copy()
        return arr

    def string(self, bound: int | None, path: str) -> str:
        """Decode a UTF-8 string (length counts the NUL; a length of 0 reads as "")."""
        n = self.count(path)
        at = self.need(n, path)
        if n == 0:
            return ""
        if self.buf[at + n - 1] != 0:
            raise DecodeError("string lacks its NUL terminator", field_path=path, offset=at)
        try:
            text = bytes(self.buf[at : at + n - 1]).decode()
        except UnicodeDecodeError as exc:
            raise DecodeError(f"invalid UTF-8: {exc.reason}", field_path=path, offset=at) from None
        if bound is not None and n - 1 > bound:
            raise DecodeError(
                f"string of {n - 1} UTF-8 bytes exceeds its bound {bound}",
                field_path=path,
                offset=at,
            )
        return text

    def wstring(self, bound: int | None, path: str) -> str:
        """Decode a wstring: a count of UTF-16 code units, each sent as a uint32."""
        n = self.count(path)
        at = self.need(4 * n, path)
        units = np.frombuffer(self.buf, np.dtype(self.order + "u4"), n, at)
        if n and int(units.max()) > 0xFFFF:
            raise DecodeError("wstring code unit above 0xFFFF", field_path=path, offset=at)
        try:
            text = units.astype("<u2").tobytes().decode("utf-16-le")
        except UnicodeDecodeError as exc:
            raise DecodeError(f"invalid UTF-16: {exc.reason}", field_path=path, offset=at) from None
        if bound is not None and n > bound:
            raise DecodeError(
                f"wstring of {n} UTF-16 code units exceeds its bound {bound}",
                field_path=path,
                offset=at,
            )
        return text

    def finish(self) -> None:
        """Check that at most 3 bytes (end padding) follow the message."""
        extra = self.end - self.pos
        if extra > 3:
            raise DecodeError(f"{extra} unexpected bytes after the message", offset=self.pos)


# ---------------------------------------------------------------------------------------------
# Checked encoding


class _Writer:
    def __init__(self) -> None:
        self.out = bytearray(_LE_HEADER)

    def align(self, size: int) -> None:
        pad = -(len(self.out) - _ORIGIN) % size
        if pad:
            self.out += bytes(pad)

    def message(self, plan: MessagePlan, msg: object, path: str) -> None:
        if not isinstance(msg, plan.cls):
            raise EncodeError(
                f"expected a {plan.name} message, got {type(msg).__name__}", field_path=path
            )
        if plan.empty:
            self.out.append(0)
            return
        for fld in plan.fields:
            sub = _join(path, fld.name)
            try:
                value = getattr(msg, fld.attr)
            except AttributeError:
                raise EncodeError("the field is missing", field_path=sub) from None
            self.field(fld, value, sub)

    def field(self, fld: FieldPlan, value: object, path: str) -> None:
        if fld.array is ArrayKind.SCALAR:
            self.element(fld, value, path)
            return
        if fld.kind is Kind.PRIMITIVE:
            assert fld.prim is not None
            arr = _as_array(fld.prim, value, path)
            self.check_count(fld, len(arr), path)
            if fld.is_sequence:
                self.count(len(arr))
            if len(arr):
                self.align(fld.prim.size)
            self.out += arr.tobytes()
            return
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
            raise EncodeError(f"expected a list, got {type(value).__name__}", field_path=path)
        self.check_count(fld, len(value), path)
        if fld.is_sequence:
            self.count(len(value))
        for i, item in enumerate(value):
            self.element(fld, item, f"{path}[{i}]")

    def check_count(self, fld: FieldPlan, n: int, path: str) -> None:
        if fld.array is ArrayKind.FIXED and n != fld.array_size:
            raise EncodeError(f"{n} elements, expected exactly {fld.array_size}", field_path=path)
        if fld.array is ArrayKind.BOUNDED and fld.array_size is not None and n > fld.array_size:
            raise EncodeError(f"{n} elements exceed the bound {fld.array_size}", field_path=path)
        if n > 0xFFFFFFFF:
            raise EncodeError(f"{n} elements do not fit a uint32 count", field_path=path)

    def count(self, n: int) -> None:
        self.align(4)
        self.out += struct.pack("<I", n)

    def element(self, fld: FieldPlan, value: object, path: str) -> None:
        if fld.kind is Kind.PRIMITIVE:
            assert fld.prim is not None
            self.align(fld.prim.size)
            self.out += _pack_prim(fld.prim, value, path)
        elif fld.kind in (Kind.STRING, Kind.WSTRING):
            if not isinstance(value, str):
                raise EncodeError(f"expected str, got {type(value).__name__}", field_path=path)
            bound = fld.string_bound
            if fld.kind is Kind.STRING:
                data = _encode_text(value, "utf-8", path)
                if bound is not None and len(data) > bound:
                    raise EncodeError(
                        f"{len(data)} UTF-8 bytes exceed the bound {bound}", field_path=path
                    )
                self.count(len(data) + 1)
                self.out += data
                self.out.append(0)
            else:
                units = np.frombuffer(_encode_text(value, "utf-16-le", path), "<u2")
                if bound is not None and len(units) > bound:
                    raise EncodeError(
                        f"{len(units)} UTF-16 code units exceed the bound {bound}", field_path=path
                    )
                self.count(len(units))
                self.out += units.astype("<u4").tobytes()
        else:
            assert fld.nested is not None
            self.message(fld.nested, value, path)


def _encode_text(value: str, encoding: str, path: str) -> bytes:
    try:
        return value.encode(encoding)
    except UnicodeEncodeError as exc:
        raise EncodeError(f"cannot encode as {encoding}: {exc.reason}", field_path=path) from None


def _pack_prim(prim: Primitive, value: object, path: str) -> bytes:
    if prim.name == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise EncodeError(f"expected bool, got {type(value).__name__}", field_path=path)
        return b"\x01" if value else b"\x00"
    if prim.name == "byte":
        if isinstance(value, (bytes, bytearray)) and len(value) == 1:
            return bytes(value)
        if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
            value = int(value)
            if 0 <= value <= 255:
                return bytes((value,))
        raise EncodeError(f"expected one byte, got {value!r:.40}", field_path=path)
    is_float = prim.code in "fd"
    ok = (
        isinstance(value, (int, float, np.integer, np.floating))
        if is_float
        else (isinstance(value, (int, np.integer)))
    )
    if not ok or isinstance(value, (bool, np.bool_)):
        raise EncodeError(f"expected a number for {prim.name}, got {value!r:.40}", field_path=path)
    number: Any = value
    if prim.name == "float32" and number != number:
        return struct.pack("<I", float32_bits(float(number)))
    try:
        return struct.pack("<" + prim.code, float(number) if is_float else int(number))
    except (struct.error, OverflowError):
        raise EncodeError(f"{value!r} is out of range for {prim.name}", field_path=path) from None


def _as_array(prim: Primitive, value: object, path: str) -> np.ndarray[Any, Any]:
    """``value`` as a 1-D contiguous little-endian array of the primitive's dtype, or raise."""
    dtype = prim.dtype
    if isinstance(value, (bytes, bytearray, memoryview)) and dtype.itemsize == 1:
        if prim.name == "bool":
            raise EncodeError("expected bools, got bytes", field_path=path)
        arr = np.frombuffer(value, dtype)
    elif isinstance(value, str):
        raise EncodeError("expected an array, got str", field_path=path)
    else:
        try:
            arr = np.asarray(value)
        except (ValueError, TypeError, OverflowError) as exc:
            raise EncodeError(f"not an array of {prim.name}: {exc}", field_path=path) from None
    if arr.ndim != 1:
        raise EncodeError(f"expected a 1-D array, got {arr.ndim} dimensions", field_path=path)
    if arr.dtype == dtype:
        return np.ascontiguousarray(arr)
    if len(arr) == 0:
        return np.zeros(0, dtype)
    return _convert(arr, prim, path)


def _convert(arr: np.ndarray[Any, Any], prim: Primitive, path: str) -> np.ndarray[Any, Any]:
    kind = arr.dtype.kind
    target = prim.dtype
    if target.kind == "b":
        if kind != "b":
            raise EncodeError(f"expected bools, got {arr.dtype} values", field_path=path)
        return arr.astype(target)
    if target.kind in "iu":
        if kind not in "iu":
            raise EncodeError(f"expected integers, got {arr.dtype} values", field_path=path)
        info = np.iinfo(target)
        if int(arr.min()) < info.min or int(arr.max()) > info.max:
            raise EncodeError(f"values out of range for {prim.name}", field_path=path)
        return arr.astype(target)
    if kind not in "iuf":
        raise EncodeError(f"expected numbers, got {arr.dtype} values", field_path=path)
    out = arr.astype(target)
    if np.any(np.isinf(out) & np.isfinite(arr)):
        raise EncodeError(f"values out of range for {prim.name}", field_path=path)
    return out


def encode_checked(plan: MessagePlan, msg: object) -> bytes:
    """Serialize ``msg`` (header included), checking every value; EncodeError names the field."""
    writer = _Writer()
    writer.message(plan, msg, "")
    return bytes(writer.out)
