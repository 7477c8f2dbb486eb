"""Spec-set helpers shared by the file generator and the runtime class builder."""

from __future__ import annotations

from collections.abc import Callable, Mapping

from aiorobo import idl
from aiorobo.idl._spec import ActionSpec, MessageSpec, ServiceSpec

__all__ = ["Spec", "hasher", "parent_name", "top_level_specs", "with_derived"]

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


#: Suffixes of derived type names, outermost first (``_SendGoal`` is the parent of
#: ``_SendGoal_Request``).
_DERIVED = (
    "_Request",
    "_Response",
    "_Event",
    "_FeedbackMessage",
    "_Goal",
    "_Result",
    "_Feedback",
    "_SendGoal",
    "_GetResult",
)


def parent_name(name: str) -> str | None:
    """The service or action a derived type belongs to (``pkg/srv/X_Request`` -> ``pkg/srv/X``,
    ``pkg/action/F_SendGoal_Request`` -> ``pkg/action/F_SendGoal``); None for .msg types."""
    package, kind, short = name.split("/")
    if kind == "msg":
        return None
    for suffix in _DERIVED:
        if short.endswith(suffix):
            return f"{package}/{kind}/{short[: -len(suffix)]}"
    return None


def top_level_specs(specs: Mapping[str, Spec]) -> list[Spec]:
    """The specs that get a module of their own, sorted by name: every spec except the types
    derived from a service or action that is itself in ``specs`` (its module holds them).

    A derived type given alone (``pkg/srv/X_Request`` from a message definition) is top-level.
    """
    seen: dict[str, Spec] = {}
    for spec in specs.values():
        parent = parent_name(spec.name)
        if parent is None or parent not in specs:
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
