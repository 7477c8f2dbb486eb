"""RIHS01 type hashes: the TypeDescription JSON of REP-2016 and its SHA-256.

The JSON is what ``rosidl_generator_type_description`` and ``rcl/type_hash.c`` hash: the type's
fields, then every referenced type (transitive closure, sorted by name), default values
removed, constants excluded, ``json.dumps`` default separators. Services and actions hash
pseudo-structs of their derived types.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping
from typing import TypeAlias

from aiorobo._errors import InterfaceError

from ._spec import ActionSpec, ArrayKind, Field, FieldType, MessageSpec, ServiceSpec

__all__ = ["Lookup", "Spec", "TypeHasher"]

Spec: TypeAlias = MessageSpec | ServiceSpec | ActionSpec
#: Where nested types are found: a callable or a mapping from canonical name to spec.
Lookup: TypeAlias = Callable[[str], Spec] | Mapping[str, Spec]

_NESTED = 1
_BASE_IDS: dict[str, int] = {
    "int8": 2,
    "uint8": 3,
    "char": 3,  # a .msg char is uint8 in rosidl's IDL mapping (not IDL char, 13)
    "int16": 4,
    "uint16": 5,
    "int32": 6,
    "uint32": 7,
    "int64": 8,
    "uint64": 9,
    "float32": 10,
    "float64": 11,
    "bool": 15,
    "byte": 16,
    "string": 17,
    "wstring": 18,
}
_BOUNDED_STRING_IDS = {"string": 21, "wstring": 22}
_ARRAY_OFFSETS = {
    ArrayKind.SCALAR: 0,
    ArrayKind.FIXED: 48,
    ArrayKind.BOUNDED: 96,
    ArrayKind.UNBOUNDED: 144,
}

_Description = dict[str, object]
#: A type's spec, its own description and, per nested reference, the field making it.
_Individual = tuple[Spec, _Description, list[tuple[str, Field]]]


def _type_dict(field_type: FieldType) -> dict[str, object]:
    base = field_type.base
    if field_type.is_primitive:
        if field_type.string_bound is not None:
            type_id = _BOUNDED_STRING_IDS[base]
        else:
            type_id = _BASE_IDS[base]
        nested = ""
    else:
        type_id, nested = _NESTED, base
    return {
        "type_id": type_id + _ARRAY_OFFSETS[field_type.array],
        "capacity": field_type.array_size or 0,
        "string_capacity": field_type.string_bound or 0,
        "nested_type_name": nested,
    }


def _pseudo_fields(spec: ServiceSpec | ActionSpec) -> tuple[Field, ...]:
    if isinstance(spec, ServiceSpec):
        members = [
            ("request_message", spec.request.name),
            ("response_message", spec.response.name),
            ("event_message", spec.event.name),
        ]
    else:
        members = [
            ("goal", spec.goal.name),
            ("result", spec.result.name),
            ("feedback", spec.feedback.name),
            ("send_goal_service", spec.send_goal.name),
            ("get_result_service", spec.get_result.name),
            ("feedback_message", spec.feedback_message.name),
        ]
    return tuple(Field(name, FieldType(type_name)) for name, type_name in members)


def _individual(spec: Spec) -> _Individual:
    fields = spec.wire_fields if isinstance(spec, MessageSpec) else _pseudo_fields(spec)
    refs = [(f.type.base, f) for f in fields if not f.type.is_primitive]
    description: _Description = {
        "type_name": spec.name,
        "fields": [{"name": f.name, "type": _type_dict(f.type)} for f in fields],
    }
    return spec, description, refs


class TypeHasher:
    """Computes type descriptions and RIHS01 hashes over a lookup, caching per type name."""

    def __init__(self, lookup: Lookup) -> None:
        self._get: Callable[[str], Spec] = (
            lookup.__getitem__ if isinstance(lookup, Mapping) else lookup
        )
        self._individuals: dict[str, _Individual] = {}
        self._hashes: dict[str, str] = {}

    def clear(self) -> None:
        """Forget cached results (after the lookup's content changed)."""
        self._individuals.clear()
        self._hashes.clear()

    def _fetch(self, name: str, owner: Spec | None, via: Field | None) -> _Individual:
        cached = self._individuals.get(name)
        if cached is not None:
            return cached
        try:
            spec = self._get(name)
        except InterfaceError:
            if owner is None:
                raise
            spec = None
        except LookupError:
            spec = None
        if spec is None:
            where = ""
            if owner is not None and via is not None:
                where = f": field {via.name!r} of {owner.name} (no definition given or known)"
            raise InterfaceError(
                f"unknown type {name}{where}",
                path=owner.path if owner is not None else None,
                line=via.line if via is not None and via.line else None,
                column=via.column if via is not None and via.line else None,
            )
        result = _individual(spec)
        self._individuals[name] = result
        return result

    def description(self, name: str) -> dict[str, object]:
        """The TypeDescription of ``name`` as hashed (no ``default_value`` keys)."""
        top_spec, top, refs = self._fetch(name, None, None)
        closure: dict[str, _Description] = {}
        pending = [(ref, top_spec, via) for ref, via in refs]
        while pending:
            ref, owner, via = pending.pop()
            if ref in closure or ref == name:
                continue
            spec, description, nested = self._fetch(ref, owner, via)
            closure[ref] = description
            pending.extend((n, spec, f) for n, f in nested)
        referenced = [closure[key] for key in sorted(closure)]
        return {"type_description": top, "referenced_type_descriptions": referenced}

    def description_json(self, name: str) -> str:
        """The exact text RIHS01 hashes: ``json.dumps`` with its default separators."""
        return json.dumps(self.description(name))

    def type_hash(self, name: str) -> str:
        """``"RIHS01_"`` + the SHA-256 hex digest of :meth:`description_json`."""
        cached = self._hashes.get(name)
        if cached is None:
            digest = hashlib.sha256(self.description_json(name).encode("utf-8")).hexdigest()
            cached = self._hashes[name] = f"RIHS01_{digest}"
        return cached
