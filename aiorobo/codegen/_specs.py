"""Spec-set helpers shared by the file generator and the runtime class builder."""

from __future__ import annotations

from collections.abc import Callable, Mapping

from aiorobo import idl
from aiorobo.idl._spec import ActionSpec, MessageSpec, ServiceSpec

__all__ = ["Spec", "hasher", "top_level_specs", "with_derived"]

Spec = MessageSpec | ServiceSpec | ActionSpec


def with_derived(specs: Mapping[str, Spec]) -> dict[str, Spec]:
    """Add every derived message and service (of services and actions) under its own name."""
    out = dict(specs)
    for spec in list(specs.values()):
        if isinstance(spec, ServiceSpec | ActionSpec):
            for message in spec.messages():
                out.setdefault(message.name, message)
        if isinstance(spec, ActionSpec):
            out.setdefault(spec.send_goal.name, spec.send_goal)
            out.setdefault(spec.get_result.name, spec.get_result)
    return out


def top_level_specs(specs: Mapping[str, Spec]) -> list[Spec]:
    """The specs that have a file of their own (not derived types), sorted by name."""
    seen: dict[str, Spec] = {}
    for spec in specs.values():
        derived = isinstance(spec, MessageSpec) and spec.name.split("/")[1] != "msg"
        derived_service = isinstance(spec, ServiceSpec) and spec.name.split("/")[1] == "action"
        if not (derived or derived_service):
            seen[spec.name] = spec
    return [seen[name] for name in sorted(seen)]


def hasher(specs: Mapping[str, Spec]) -> Callable[[str], str]:
    """A cached ``name -> RIHS01 type hash`` function over ``specs``."""
    cache: dict[str, str] = {}

    def type_hash(name: str) -> str:
        if name not in cache:
            cache[name] = idl.type_hash(name, specs)
        return cache[name]

    return type_hash
