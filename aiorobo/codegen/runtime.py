"""The one runtime module that generated message code imports: public and stable.

Every module that ``python -m aiorobo.codegen`` writes (the shipped ``interfaces`` package, the
runtime's own ``aiorobo._msgs``, a user's generated packages) and every class that
:func:`aiorobo.codegen.build_classes` builds imports aiorobo only through this module, so the
runtime can move its internals without regenerating anyone's code. What it offers:

- the bases :class:`Message`, :class:`Service`, :class:`Action`;
- the field annotations of the primitive types (``Int32``, ``Float64``, ``Str`` ...) and the
  helpers ``array_of``, ``array_default``, ``bounded_str``, ``bounded_wstr``;
- the spec classes that ``__ros_spec__`` is built from (``MessageSpec``, ``Field``, ...);
- :class:`TimeMixin` and :class:`DurationMixin`, the helpers of ``builtin_interfaces``' Time
  and Duration.

A name leaves this module only after a release in which generated code stopped using it.
"""

from __future__ import annotations

from aiorobo._message import Action, Message, Service
from aiorobo._message_fields import (
    Bool,
    Byte,
    Char,
    Float32,
    Float64,
    Int8,
    Int16,
    Int32,
    Int64,
    Str,
    UInt8,
    UInt16,
    UInt32,
    UInt64,
    array_default,
    array_of,
    bounded_str,
    bounded_wstr,
)
from aiorobo._stamp import DurationMixin, TimeMixin
from aiorobo.idl._spec import (
    ActionSpec,
    ArrayKind,
    Constant,
    Field,
    FieldType,
    MessageSpec,
    ServiceSpec,
)

__all__ = (
    "Action",
    "ActionSpec",
    "ArrayKind",
    "Bool",
    "Byte",
    "Char",
    "Constant",
    "DurationMixin",
    "Field",
    "FieldType",
    "Float32",
    "Float64",
    "Int8",
    "Int16",
    "Int32",
    "Int64",
    "Message",
    "MessageSpec",
    "Service",
    "ServiceSpec",
    "Str",
    "TimeMixin",
    "UInt8",
    "UInt16",
    "UInt32",
    "UInt64",
    "array_default",
    "array_of",
    "bounded_str",
    "bounded_wstr",
)
