"""Build Message/Service/Action classes at runtime from specs, without writing files."""

from __future__ import annotations

import builtins
import importlib
import sys
import types
from collections.abc import Callable, Iterable, Mapping

from aiorobo import idl
from aiorobo._errors import InterfaceError
from aiorobo.codegen._render import RenderedModule, module_name_of, render_module, snake_case
from aiorobo.codegen._specs import Spec, hasher, parent_name, top_level_specs, with_derived
from aiorobo.idl._spec import MessageSpec

__all__ = ["build_classes"]

_DYNAMIC_ROOT = "_aiorobo_dynamic"


def _import_shipped(name: str) -> type:
    module = importlib.import_module(module_name_of(name))
    cls: type = getattr(module, name.rsplit("/", 1)[-1])
    return cls


def build_classes(
    interfaces: Mapping[str, Spec] | Iterable[Spec],
    *,
    resolve: Callable[[str], type] | None = None,
    reuse_known: bool = True,
) -> dict[str, type]:
    """Build classes for specs at runtime (no files): canonical name -> class.

    Every message, service and action (derived types included) of ``interfaces`` gets a class.
    Types referenced but not given are found with ``resolve`` (default: the shipped
    ``interfaces`` package). With ``reuse_known``, a given type whose hash equals the already
    known class's (``resolve(name)``) reuses that class instead of building a twin.
    """
    given = interfaces if isinstance(interfaces, Mapping) else {s.name: s for s in interfaces}
    specs = with_derived(given)
    idl.check_acyclic(specs)
    find = resolve or _import_shipped
    lookup = _Lookup(specs, find)
    type_hash = hasher(lookup)
    built: dict[str, type] = {}
    rendered: dict[str, tuple[Spec, RenderedModule]] = {}
    for spec in top_level_specs(specs):
        if reuse_known and (known := _known(spec, find, type_hash)) is not None:
            built.update(known)
            continue
        rendered[spec.name] = (spec, render_module(spec, type_hash))
    for name in _dependency_order(rendered):
        spec, module = rendered[name]
        namespace = _exec_module(spec, module, built, find)
        for export in module.exports:
            cls = namespace[export]
            assert isinstance(cls, type)
            built[getattr(cls, "__ros_type__")] = cls  # noqa: B009
    return built


class _Lookup(dict[str, Spec]):
    """Specs given to build_classes, falling back to the specs of already known classes."""

    def __init__(self, specs: Mapping[str, Spec], find: Callable[[str], type]) -> None:
        super().__init__(specs)
        self._find = find

    def __missing__(self, name: str) -> Spec:
        try:
            spec: Spec = self._find(name).__ros_spec__  # type: ignore[attr-defined]
        except (ImportError, AttributeError, InterfaceError, KeyError) as exc:
            raise InterfaceError(f"unknown type {name}: no definition given or known") from exc
        self[name] = spec
        return spec


def _known(
    spec: Spec, find: Callable[[str], type], type_hash: Callable[[str], str]
) -> dict[str, type] | None:
    try:
        cls = find(spec.name)
    except (ImportError, AttributeError, InterfaceError, KeyError):
        return None
    if getattr(cls, "__ros_hash__", None) != type_hash(spec.name):
        return None
    module = sys.modules.get(cls.__module__)
    found: dict[str, type] = {spec.name: cls}
    if module is not None:
        for value in vars(module).values():
            name = getattr(value, "__ros_type__", None)
            if isinstance(value, type) and isinstance(name, str) and name:
                found.setdefault(name, value)
    return found


def _dependency_order(rendered: Mapping[str, tuple[Spec, RenderedModule]]) -> list[str]:
    module_of = {module_name_of(name): name for name in rendered}
    order: list[str] = []
    state: dict[str, int] = {}

    def visit(name: str) -> None:
        if state.get(name) == 2:
            return
        if state.get(name) == 1:
            raise InterfaceError(f"recursive message definition involving {name}")
        state[name] = 1
        for dep in sorted(rendered[name][1].external.values()):
            owner = dep if dep in rendered else module_of.get(module_name_of(dep))
            if owner is not None and owner != name:
                visit(owner)
        state[name] = 2
        order.append(name)

    for name in sorted(rendered):
        visit(name)
    return order


def _exec_module(
    spec: Spec, module: RenderedModule, built: Mapping[str, type], find: Callable[[str], type]
) -> dict[str, object]:
    module_name = module_name_of(spec.name, f"{_DYNAMIC_ROOT}.")
    if isinstance(spec, MessageSpec) and parent_name(spec.name) is not None:
        # a derived type given alone: its own module, not its service's or action's
        package, kind, short = spec.name.split("/")
        module_name = f"{_DYNAMIC_ROOT}.{package}.{kind}._{snake_case(short)}"
    mod = types.ModuleType(module_name, f"runtime classes of {spec.name}")
    namespace = mod.__dict__
    namespace["__builtins__"] = builtins
    for alias, canonical in module.external.items():
        namespace[alias] = built[canonical] if canonical in built else find(canonical)
    sys.modules[module_name] = mod
    exec(compile(module.source, f"<aiorobo.codegen {spec.name}>", "exec"), namespace)
    return namespace
