"""Sans-IO parser of ROS 2 interface files, and RIHS01 type hashing (stdlib only).

Parse ``.msg``/``.srv``/``.action`` text into frozen specs (:class:`MessageSpec`,
:class:`ServiceSpec`, :class:`ActionSpec`), load package trees into an :class:`InterfaceSet`,
compute RIHS01 type hashes and the concatenated ``ros2msg`` definitions MCAP/rosbag2 store.
Every problem is an :class:`aiorobo.InterfaceError` naming file, line and column.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ._definition import concatenate_definition as concatenate_definition
    from ._definition import parse_definition as parse_definition
    from ._derived import message_text as message_text
    from ._derived import parse_action as parse_action
    from ._derived import parse_service as parse_service
    from ._hashing import Lookup as Lookup
    from ._hashing import Spec as Spec
    from ._interface_set import InterfaceSet as InterfaceSet
    from ._interface_set import check_acyclic as check_acyclic
    from ._interface_set import type_description_json as type_description_json
    from ._interface_set import type_hash as type_hash
    from ._loader import load_package as load_package
    from ._loader import load_tree as load_tree
    from ._loader import parse_file as parse_file
    from ._msg_parser import parse_message as parse_message
    from ._names import reserved_field_name as reserved_field_name
    from ._spec import PRIMITIVE_TYPES as PRIMITIVE_TYPES
    from ._spec import ActionSpec as ActionSpec
    from ._spec import ArrayKind as ArrayKind
    from ._spec import Constant as Constant
    from ._spec import Field as Field
    from ._spec import FieldType as FieldType
    from ._spec import MessageSpec as MessageSpec
    from ._spec import ServiceSpec as ServiceSpec

# Loaded on first use: generated message modules import only ``_spec``, so that importing an
# interface does not pay for the parser and the hashing code.
_LAZY: dict[str, str] = {
    "concatenate_definition": "_definition",
    "parse_definition": "_definition",
    "message_text": "_derived",
    "parse_action": "_derived",
    "parse_service": "_derived",
    "Lookup": "_hashing",
    "Spec": "_hashing",
    "InterfaceSet": "_interface_set",
    "check_acyclic": "_interface_set",
    "type_description_json": "_interface_set",
    "type_hash": "_interface_set",
    "load_package": "_loader",
    "load_tree": "_loader",
    "parse_file": "_loader",
    "parse_message": "_msg_parser",
    "reserved_field_name": "_names",
    "PRIMITIVE_TYPES": "_spec",
    "ActionSpec": "_spec",
    "ArrayKind": "_spec",
    "Constant": "_spec",
    "Field": "_spec",
    "FieldType": "_spec",
    "MessageSpec": "_spec",
    "ServiceSpec": "_spec",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


__all__ = [
    "PRIMITIVE_TYPES",
    "ActionSpec",
    "ArrayKind",
    "Constant",
    "Field",
    "FieldType",
    "InterfaceSet",
    "Lookup",
    "MessageSpec",
    "ServiceSpec",
    "Spec",
    "check_acyclic",
    "concatenate_definition",
    "load_package",
    "load_tree",
    "message_text",
    "parse_action",
    "parse_definition",
    "parse_file",
    "parse_message",
    "parse_service",
    "reserved_field_name",
    "type_description_json",
    "type_hash",
]
