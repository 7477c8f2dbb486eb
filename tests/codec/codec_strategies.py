"""Hypothesis strategies derived from a message class's spec."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from hypothesis import strategies as st

from aiorobo.idl import ArrayKind, FieldType, MessageSpec

_INT_RANGES = {
    "int8": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "char": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
_DTYPES = {
    "bool": "bool", "byte": "u1", "char": "u1", "int8": "i1", "uint8": "u1",
    "int16": "<i2", "uint16": "<u2", "int32": "<i4", "uint32": "<u4",
    "int64": "<i8", "uint64": "<u8", "float32": "<f4", "float64": "<f8",
}  # fmt: skip
MAX_SEQUENCE = 4


def _scalar(base: str, string_bound: int | None) -> st.SearchStrategy[Any]:
    if base == "bool":
        return st.booleans()
    if base == "byte":
        return st.binary(min_size=1, max_size=1)
    if base in _INT_RANGES:
        lo, hi = _INT_RANGES[base]
        return st.integers(lo, hi)
    if base == "float32":
        return st.floats(width=32)
    if base == "float64":
        return st.floats()
    assert base in ("string", "wstring"), base
    text = st.text(max_size=string_bound if string_bound is not None else 12)
    if string_bound is None:
        return text
    # bounds count what the wire counts: UTF-8 bytes (string), UTF-16 code units (wstring)
    encoding, unit = ("utf-8", 1) if base == "string" else ("utf-16-le", 2)
    return text.filter(lambda s: len(s.encode(encoding, "surrogatepass")) <= unit * string_bound)


def _sizes(ftype: FieldType, longest: int = MAX_SEQUENCE) -> tuple[int, int]:
    if ftype.array is ArrayKind.FIXED:
        assert ftype.array_size is not None
        return ftype.array_size, ftype.array_size
    if ftype.array is ArrayKind.BOUNDED:
        assert ftype.array_size is not None
        return 0, min(ftype.array_size, longest)
    return 0, longest


def _field(cls: type, name: str, ftype: FieldType) -> st.SearchStrategy[Any]:
    if not ftype.is_primitive:
        nested = messages(cls._nested_classes()[name])  # type: ignore[attr-defined]
        if not ftype.is_array:
            return nested
        lo, hi = _sizes(ftype, 2)
        return st.lists(nested, min_size=lo, max_size=hi)
    element = _scalar(ftype.base, ftype.string_bound)
    if not ftype.is_array:
        return element
    lo, hi = _sizes(ftype)
    values = st.lists(element, min_size=lo, max_size=hi)
    if ftype.base == "byte":
        return values.map(lambda items: np.frombuffer(b"".join(items), np.uint8))
    if ftype.base in _DTYPES:
        dtype = np.dtype(_DTYPES[ftype.base])
        return values.map(lambda items: np.array(items, dtype=dtype))
    return values


@functools.cache
def messages(cls: type) -> st.SearchStrategy[Any]:
    """Random valid instances of message class ``cls``."""
    spec: MessageSpec = cls.__ros_spec__  # type: ignore[attr-defined]
    fields = {f.name: _field(cls, f.name, f.type) for f in spec.fields}
    return st.fixed_dictionaries(fields).map(lambda values: cls(**values))


def has_wstring(cls: type) -> bool:
    """True when ``cls`` or a nested type has a wstring field (rosbags cannot encode those)."""
    spec: MessageSpec = cls.__ros_spec__  # type: ignore[attr-defined]
    for fld in spec.fields:
        if fld.type.base == "wstring":
            return True
        if not fld.type.is_primitive and has_wstring(cls._nested_classes()[fld.name]):  # type: ignore[attr-defined]
            return True
    return False
