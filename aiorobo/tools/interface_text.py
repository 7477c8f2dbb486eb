"""What ``aiorobo interface list | package | show`` print: the shipped interface names (read from
the files, nothing imported) and a type's definition with nested types expanded, as
``ros2 interface show`` prints it."""

from __future__ import annotations

from typing import Any

from aiorobo import InterfaceError, get_interface
from aiorobo.codegen import shipped_root

__all__ = ["KINDS", "interface_names", "package_names", "show"]

KINDS = {"msg": ".msg", "srv": ".srv", "action": ".action"}


def package_names() -> list[str]:
    """The shipped interface packages."""
    root = shipped_root()
    return sorted(p.name for p in root.iterdir() if (p / "__init__.py").exists())


def interface_names(kind: str | None = None, package: str | None = None) -> list[str]:
    """``pkg/kind/Name`` of every shipped interface (of one kind and/or package)."""
    root = shipped_root()
    packages = package_names()
    if package is not None:
        if package not in packages:
            raise InterfaceError(
                f"unknown interface package {package!r} (known: {', '.join(packages)})"
            )
        packages = [package]
    names: list[str] = []
    for pkg in packages:
        for k, suffix in KINDS.items():
            if kind is not None and k != kind:
                continue
            folder = root / pkg / k
            if folder.is_dir():
                names += [f"{pkg}/{k}/{f.stem}" for f in sorted(folder.glob(f"*{suffix}"))]
    return names


def _field_lines(spec: Any, depth: int, expand: bool) -> list[str]:
    lines: list[str] = []
    indent = "\t" * depth
    for constant in spec.constants:
        lines.append(
            f"{indent}{constant.type} {constant.name}={constant.value_text or constant.value}"
        )
    for field in spec.fields:
        default = f" {field.default_text}" if field.default_text else ""
        lines.append(f"{indent}{field.type} {field.name}{default}")
        if expand and not field.type.is_primitive:
            nested = get_interface(field.type.base).__ros_spec__
            lines += _field_lines(nested, depth + 1, expand)
    return lines


def _expanded_source(spec: Any, expand: bool) -> list[str]:
    """The message's own text (comments kept), each nested field followed by its type."""
    lines: list[str] = []
    by_name = {f.name: f for f in spec.fields}
    for raw in spec.source.rstrip("\n").splitlines():
        lines.append(raw)
        code = raw.split("#", 1)[0].split()
        if not expand or len(code) < 2 or "=" in code[1]:
            continue
        field = by_name.get(code[1])
        if field is not None and not field.type.is_primitive:
            lines += _field_lines(get_interface(field.type.base).__ros_spec__, 1, expand)
    return lines


def show(type_name: str, *, expand: bool = True) -> str:
    """The definition of a message, service or action (``---`` between the parts)."""
    cls = get_interface(type_name)
    spec = cls.__ros_spec__
    if hasattr(spec, "goal"):
        parts = [spec.goal, spec.result, spec.feedback]
    elif hasattr(spec, "request"):
        parts = [spec.request, spec.response]
    else:
        parts = [spec]
    blocks = ["\n".join(_expanded_source(part, expand)) for part in parts]
    return "\n---\n".join(blocks).strip("\n") + "\n"
