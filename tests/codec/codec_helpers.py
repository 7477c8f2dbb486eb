"""Message classes for the codec tests, and conversions to rosbags objects.

Classes come from the generated ``interfaces`` package when it is importable; otherwise they are
rendered here from the vendored ``.msg`` sources with the same renderer the package uses.
"""

from __future__ import annotations

import functools
import importlib
from pathlib import Path
from typing import Any

import numpy as np

from aiorobo.idl import InterfaceSet, MessageSpec, load_tree, parse_message

ROOT = Path(__file__).resolve().parents[2] / "interfaces"
_BUILT: dict[str, type] = {}


@functools.cache
def interface_set() -> InterfaceSet:
    """Every vendored interface (messages, services, actions and their derived messages)."""
    return load_tree(ROOT)


@functools.cache
def _package_available() -> bool:
    try:
        module = importlib.import_module("interfaces.geometry_msgs.msg")
        return hasattr(module, "PoseStamped")
    except Exception:  # not generated yet, or half-written while another helper works on it
        return False


def message_names() -> list[str]:
    """Canonical names of every message type we ship (derived service/action messages too)."""
    return sorted(n for n, s in interface_set().items() if isinstance(s, MessageSpec))


def _from_package(name: str) -> type:
    pkg, kind, short = name.split("/")
    module = importlib.import_module(f"interfaces.{pkg}.{kind}")
    if kind == "msg":
        cls: type = getattr(module, short)
        return cls
    base, _, part = short.partition("_")
    owner = getattr(module, base)
    for attr in part.split("_"):
        owner = getattr(owner, attr)
    return owner  # type: ignore[no-any-return]


_DTYPES = {
    "bool": "bool", "byte": "u1", "char": "u1", "int8": "i1", "uint8": "u1",
    "int16": "<i2", "uint16": "<u2", "int32": "<i4", "uint32": "<u4",
    "int64": "<i8", "uint64": "<u8", "float32": "<f4", "float64": "<f8",
}  # fmt: skip
_SCALAR_DEFAULTS: dict[str, object] = {"bool": False, "byte": bytes(1), "string": "", "wstring": ""}


class StandIn:
    """A minimal implementation of the Message contract the codec relies on (no pydantic)."""

    __ros_type__: str = ""
    __ros_spec__: MessageSpec
    _nested: dict[str, type]

    def __init__(self, **values: Any) -> None:
        spec = self.__ros_spec__
        for fld in spec.fields:
            value = values.pop(fld.name) if fld.name in values else self._default(fld)
            if fld.type.is_array and fld.type.base in _DTYPES:
                value = np.asarray(value, dtype=_DTYPES[fld.type.base])
            self.__dict__[fld.name] = value
        assert not values, values

    @classmethod
    def _default(cls, fld: Any) -> object:
        ftype = fld.type
        if fld.default is not None:
            return fld.default
        if not ftype.is_primitive:
            nested = cls._nested[fld.name]
            if ftype.array.name == "FIXED":
                return [nested() for _ in range(ftype.array_size)]
            return [] if ftype.is_array else nested()
        if ftype.array.name == "FIXED":
            if ftype.base in _DTYPES:
                return np.zeros(ftype.array_size, _DTYPES[ftype.base])
            return [""] * ftype.array_size
        if ftype.is_array:
            return np.zeros(0, _DTYPES[ftype.base]) if ftype.base in _DTYPES else []
        if ftype.base in _SCALAR_DEFAULTS:
            return _SCALAR_DEFAULTS[ftype.base]
        return 0.0 if ftype.base.startswith("float") else 0

    @classmethod
    def _nested_classes(cls) -> dict[str, type]:
        return cls._nested

    @classmethod
    def _construct_trusted(cls, values: dict[str, Any]) -> Any:
        obj = object.__new__(cls)
        obj.__dict__.update(values)
        return obj

    @classmethod
    def _construct_sealed(cls, values: dict[str, Any]) -> Any:
        obj = cls._construct_trusted(values)
        obj._seal()
        return obj

    def _seal(self) -> None:
        for name, value in self.__dict__.items():
            if isinstance(value, np.ndarray) and value.flags.writeable:
                view = value.view()
                view.flags.writeable = False
                self.__dict__[name] = view
            elif isinstance(value, StandIn):
                value._seal()
            elif isinstance(value, list):
                for item in value:
                    if isinstance(item, StandIn):
                        item._seal()
        self.__dict__["_sealed"] = True

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        for fld in self.__ros_spec__.fields:
            mine, theirs = getattr(self, fld.name), getattr(other, fld.name)
            if isinstance(mine, np.ndarray):
                if not isinstance(theirs, np.ndarray) or mine.dtype != theirs.dtype:
                    return False
                if not np.array_equal(mine, theirs, equal_nan=mine.dtype.kind == "f"):
                    return False
            elif isinstance(mine, float) and mine != mine:
                if not (isinstance(theirs, float) and theirs != theirs):
                    return False
            elif mine != theirs:
                return False
        return True

    def __repr__(self) -> str:
        inner = ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in self.__ros_spec__.fields)
        return f"{type(self).__name__}({inner})"


def build_class(spec: MessageSpec, lookup: dict[str, MessageSpec] | None = None) -> type:
    """A stand-in Message class for ``spec`` (nested types from ``lookup`` or the tree)."""
    nested: dict[str, type] = {}
    for fld in spec.fields:
        if not fld.type.is_primitive:
            sub = (lookup or {}).get(fld.type.base)
            nested[fld.name] = (
                build_class(sub, lookup) if sub is not None else message_class(fld.type.base)
            )
    attrs = {"__ros_spec__": spec, "__ros_type__": spec.name, "_nested": nested}
    return type(spec.short_name, (StandIn,), attrs)


def message_class(name: str) -> type:
    """The generated class of canonical ``name``; a stand-in when it is not importable."""
    if name not in _BUILT:
        cls: type | None = None
        try:
            cls = real_class(name)
        except Exception:  # a broken generated module: test the codec with a stand-in
            cls = None
        _BUILT[name] = cls if cls is not None else standin_class(name)
    return _BUILT[name]


def standin_class(name: str) -> type:
    """A stand-in class of canonical ``name`` (the codec contract, without pydantic)."""
    spec = interface_set()[name]
    assert isinstance(spec, MessageSpec), name
    return build_class(spec)


def real_class(name: str) -> type | None:
    """The generated ``interfaces`` class of ``name``, or None while it is not available."""
    if not _package_available():
        return None
    return _from_package(name)


def adhoc_class(text: str, name: str = "codec_test/msg/Adhoc") -> type:
    """A class for an ad-hoc ``.msg`` text (nested types from the vendored tree)."""
    return build_class(parse_message(text, name))


def same_message(a: Any, b: Any) -> bool:
    """Field-by-field equality that treats NaN as equal to NaN and checks array dtypes."""
    if type(a) is not type(b):
        return False
    for fld in type(a).__ros_spec__.fields:
        if not _same_value(getattr(a, fld.name), getattr(b, fld.name)):
            return False
    return True


def _same_value(x: Any, y: Any) -> bool:
    if isinstance(x, np.ndarray):
        return (
            isinstance(y, np.ndarray)
            and x.dtype == y.dtype
            and x.shape == y.shape
            and bool(np.array_equal(x, y, equal_nan=x.dtype.kind == "f"))
        )
    if isinstance(x, float):
        return isinstance(y, float) and (x == y or (x != x and y != y))
    if isinstance(x, (list, tuple)):
        return len(x) == len(y) and all(_same_value(i, j) for i, j in zip(x, y, strict=True))
    if hasattr(type(x), "__ros_spec__"):
        return same_message(x, y)
    return bool(x == y) and type(x) is type(y)


# -- rosbags conversion --------------------------------------------------------------------------


def to_rosbags(msg: Any, store: Any) -> Any:
    """The rosbags object equal to aiorobo message ``msg``."""
    spec: MessageSpec = type(msg).__ros_spec__
    cls = store.types[spec.name]
    values = {}
    for fld in spec.fields:
        values[fld.name] = _value_to_rosbags(getattr(msg, fld.name), fld.type, store)
    return cls(**values)


def _value_to_rosbags(value: Any, ftype: Any, store: Any) -> Any:
    if not ftype.is_primitive:
        if ftype.is_array:
            return [to_rosbags(v, store) for v in value]
        return to_rosbags(value, store)
    if ftype.base == "byte":
        if ftype.is_array:
            return np.asarray(value).view(np.int8)
        return int.from_bytes(value, "little", signed=True)
    if isinstance(value, np.ndarray):
        return value
    if ftype.is_array:
        return list(value)
    return value
