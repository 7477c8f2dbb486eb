"""The codec's view of a message type: a tree of field plans built from a class's spec.

Both the generated (fast) coders and the interpreted (checking) coders walk this tree. It is
built from ``cls.__ros_spec__`` and ``cls._nested_classes()`` only (the Message contract), so
the codec never imports the Message base itself.
"""

from __future__ import annotations

import enum
import keyword
from dataclasses import dataclass
from typing import Any

import numpy as np

from aiorobo._errors import InterfaceError
from aiorobo.idl._spec import ArrayKind, Field, MessageSpec

__all__ = [
    "PRIMITIVES",
    "FieldPlan",
    "Kind",
    "MessagePlan",
    "Primitive",
    "plan_for",
]


@dataclass(frozen=True, slots=True)
class Primitive:
    """Wire facts of one fixed-size primitive: struct code, size (= alignment), numpy dtype."""

    name: str
    code: str
    size: int
    dtype: np.dtype[Any]


def _prim(name: str, code: str, size: int, dtype: str) -> Primitive:
    return Primitive(name, code, size, np.dtype(dtype))


#: Every fixed-size primitive. ``bool`` is read as ``B`` and checked to be 0 or 1.
PRIMITIVES: dict[str, Primitive] = {
    p.name: p
    for p in (
        _prim("bool", "?", 1, "bool"),
        _prim("byte", "c", 1, "u1"),
        _prim("char", "B", 1, "u1"),
        _prim("int8", "b", 1, "i1"),
        _prim("uint8", "B", 1, "u1"),
        _prim("int16", "h", 2, "<i2"),
        _prim("uint16", "H", 2, "<u2"),
        _prim("int32", "i", 4, "<i4"),
        _prim("uint32", "I", 4, "<u4"),
        _prim("int64", "q", 8, "<i8"),
        _prim("uint64", "Q", 8, "<u8"),
        _prim("float32", "f", 4, "<f4"),
        _prim("float64", "d", 8, "<f8"),
    )
}


class Kind(enum.Enum):
    """What one element of a field is on the wire."""

    PRIMITIVE = "primitive"
    STRING = "string"
    WSTRING = "wstring"
    NESTED = "nested"


@dataclass(frozen=True, slots=True, eq=False)
class FieldPlan:
    """One field: element kind, repetition, bounds and (for nested fields) the nested plan."""

    name: str
    kind: Kind
    array: ArrayKind
    #: N of ``T[N]`` / ``T[<=N]``, else None.
    array_size: int | None
    #: N of ``string<=N`` / ``wstring<=N``, else None.
    string_bound: int | None
    prim: Primitive | None
    nested: MessagePlan | None

    @property
    def attr(self) -> str:
        """The attribute holding the field's value on a message object."""
        return self.name

    @property
    def is_sequence(self) -> bool:
        """True for bounded and unbounded arrays (a count on the wire)."""
        return self.array in (ArrayKind.BOUNDED, ArrayKind.UNBOUNDED)

    def element_min_size(self) -> int:
        """A lower bound of the wire size of one element (no padding counted), at least 1."""
        if self.kind is Kind.PRIMITIVE:
            assert self.prim is not None
            return self.prim.size
        if self.kind is Kind.NESTED:
            assert self.nested is not None
            return self.nested.min_size
        return 4

    def min_size(self) -> int:
        """A lower bound of the field's wire size."""
        if self.array is ArrayKind.SCALAR:
            return self.element_min_size()
        if self.array is ArrayKind.FIXED:
            assert self.array_size is not None
            return self.array_size * self.element_min_size()
        return 4


@dataclass(eq=False, slots=True)
class MessagePlan:
    """A message type as the codec sees it."""

    cls: Any
    name: str
    fields: tuple[FieldPlan, ...]
    #: True for a message without fields: one dummy byte on the wire.
    empty: bool
    min_size: int
    #: ``cls._construct_sealed``, bound once (builds the message already sealed).
    constructor: Any = None
    #: ``cls._sealed_parts()``: how the constructor builds it, for decoders that inline it
    #: (None for a class without it: the decoders call the constructor)
    parts: tuple[Any, ...] | None = None


def _attr_ok(name: str) -> bool:
    return name.isidentifier() and not keyword.iskeyword(name)


def _field_plan(cls: Any, fld: Field, stack: tuple[str, ...]) -> FieldPlan:
    ftype = fld.type
    prim: Primitive | None = None
    nested: MessagePlan | None = None
    if ftype.base == "string":
        kind = Kind.STRING
    elif ftype.base == "wstring":
        kind = Kind.WSTRING
    elif ftype.base in PRIMITIVES:
        kind = Kind.PRIMITIVE
        prim = PRIMITIVES[ftype.base]
    else:
        kind = Kind.NESTED
        nested_classes = cls._nested_classes()
        try:
            nested_cls = nested_classes[fld.name]
        except KeyError:
            raise InterfaceError(
                f"{cls.__ros_type__}: no nested class for field {fld.name!r}"
            ) from None
        nested = _build(nested_cls, stack)
    if not _attr_ok(fld.name):
        raise InterfaceError(f"{cls.__ros_type__}: field name {fld.name!r} is not an identifier")
    return FieldPlan(
        name=fld.name,
        kind=kind,
        array=ftype.array,
        array_size=ftype.array_size,
        string_bound=ftype.string_bound,
        prim=prim,
        nested=nested,
    )


def _build(cls: Any, stack: tuple[str, ...]) -> MessagePlan:
    spec: MessageSpec = cls.__ros_spec__
    if spec.name in stack:
        raise InterfaceError(f"recursive message type {spec.name} is not supported by the codec")
    inner = (*stack, spec.name)
    fields = tuple(_field_plan(cls, f, inner) for f in spec.fields)
    min_size = max(1, sum(f.min_size() for f in fields))
    return MessagePlan(
        cls=cls,
        name=spec.name,
        fields=fields,
        empty=not fields,
        min_size=min_size,
        constructor=_sealed_constructor(cls),
        parts=cls._sealed_parts() if hasattr(cls, "_sealed_parts") else None,
    )


def plan_for(cls: Any) -> MessagePlan:
    """The plan of message class ``cls`` (built from its spec and nested classes)."""
    return _build(cls, ())


def _sealed_constructor(cls: Any) -> Any:
    """The fastest way to build a sealed instance of ``cls`` from decoded values."""
    factory = getattr(cls, "_sealed_factory", None)
    return factory() if factory is not None else cls._construct_sealed
