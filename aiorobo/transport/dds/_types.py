"""DDS topic types for aiorobo's messages: the binding's type, aiorobo's bytes.

The Cyclone binding needs a type class to create a topic: it takes the DDS type name and the
XTypes type information from it, and checks every sample against it. We build that class
from the message's spec (same name ``pkg::msg::dds_::Name_``, same members, same layout as
rosidl's IDL), but never let the binding serialize: publishers write aiorobo's own CDR bytes
(encapsulation header included) and subscriptions decode the bytes they take with aiorobo's
codec. Requests and replies get the 16-byte request header as two leading members.
"""

from __future__ import annotations

import keyword
import threading
from typing import Any

from cyclonedds.idl import IdlStruct, make_idl_struct
from cyclonedds.idl import types as _idl_types

from aiorobo._errors import InterfaceError
from aiorobo.idl import MessageSpec
from aiorobo.transport.dds._names import dds_type_name

__all__ = ["HEADER_FIELDS", "topic_type"]

t: Any = _idl_types  # the binding's type markers (subscripted at run time)
#: ROS primitives as XTypes 1.2 types: Cyclone 0.10 (ROS 2 Jazzy's) knows no TK_INT8/TK_UINT8
#: and cannot resolve a type that uses them; its idlc writes octet for uint8 and char for int8
_PRIMITIVES: dict[str, Any] = {
    "bool": bool,
    "byte": t.byte,
    "char": t.byte,
    "float32": t.float32,
    "float64": t.float64,
    "int8": t.char,
    "uint8": t.byte,
    "int16": t.int16,
    "uint16": t.uint16,
    "int32": t.int32,
    "uint32": t.uint32,
    "int64": t.int64,
    "uint64": t.uint64,
}
#: the request header's members, ahead of a request's or reply's own
HEADER_FIELDS = ("client_id_", "sequence_number_")
_lock = threading.Lock()
_cache: dict[tuple[str, bool], type[IdlStruct]] = {}


def _spec_of(definition: Any) -> Any:
    """The message spec ``definition`` is, or that a message class carries."""
    if isinstance(definition, MessageSpec):
        return definition
    spec = getattr(definition, "__ros_spec__", None)
    if spec is None:
        raise InterfaceError(f"{definition!r} is not a message type (it has no ROS spec)")
    return spec


def _nested(name: str) -> type[IdlStruct]:
    from aiorobo._registry import get_interface

    return _build(get_interface(name), header=False)


def _element(base: str, string_bound: int | None) -> Any:
    if base in _PRIMITIVES:
        return _PRIMITIVES[base]
    if base == "string":
        return str if string_bound is None else t.bounded_str[string_bound]
    if base == "wstring":
        raise InterfaceError("wstring fields are not supported on the DDS transport")
    return _nested(base)


def _field_type(ftype: Any) -> Any:
    element = _element(ftype.base, ftype.string_bound)
    kind = ftype.array.value
    if kind == "scalar":
        return element
    if kind == "fixed":
        return t.array[element, ftype.array_size]
    if kind == "bounded":
        return t.sequence[element, ftype.array_size]
    return t.sequence[element]


def _member(name: str) -> str:
    return name + "_" if keyword.iskeyword(name) else name


def _build(msg_type: Any, *, header: bool) -> type[IdlStruct]:
    spec = _spec_of(msg_type)
    key = (spec.name, header)
    found = _cache.get(key)
    if found is not None:
        return found
    fields: dict[str, Any] = {}
    if header:
        fields[HEADER_FIELDS[0]] = t.uint64
        fields[HEADER_FIELDS[1]] = t.int64
    for field in spec.wire_fields:
        fields[_member(field.name)] = _field_type(field.type)
    dds_name = dds_type_name(spec.name)
    cls = make_idl_struct(dds_name.rsplit("::", 1)[-1], dds_name, fields)
    _cache[key] = cls
    return cls


def topic_type(msg_type: Any, *, header: bool = False) -> type[IdlStruct]:
    """The binding's type class for ``msg_type``, a message spec or class (with the request
    header when ``header``).

    Built once per type and cached; InterfaceError when the type cannot be expressed.
    """
    with _lock:
        try:
            return _build(msg_type, header=header)
        except InterfaceError:
            raise
        except Exception as exc:
            name = getattr(msg_type, "name", None) or getattr(msg_type, "__ros_type__", msg_type)
            raise InterfaceError(f"cannot build a DDS type for {name}: {exc}") from exc
