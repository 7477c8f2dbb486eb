"""What ``aiorobo param get | dump | load | describe`` compute, over
:class:`~aiorobo.RemoteParameters` (another node's parameter services)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from aiorobo.args import PARAMETERS_KEY, load_parameter_file
from aiorobo.params import ParameterDescriptor, ParameterType, SetResult

if TYPE_CHECKING:
    from aiorobo import RemoteParameters

__all__ = ["describe_lines", "dump", "load", "value_line"]

_TYPE_WORDS = {
    ParameterType.BOOL: "Boolean",
    ParameterType.INTEGER: "Integer",
    ParameterType.DOUBLE: "Double",
    ParameterType.STRING: "String",
    ParameterType.BYTE_ARRAY: "Byte array",
    ParameterType.BOOL_ARRAY: "Boolean array",
    ParameterType.INTEGER_ARRAY: "Integer array",
    ParameterType.DOUBLE_ARRAY: "Double array",
    ParameterType.STRING_ARRAY: "String array",
}


def value_line(value: object) -> str:
    """``ros2 param get``'s line: ``Integer value is: 5``."""
    kind = ParameterType.of(value)
    if kind is ParameterType.NOT_SET:
        return "Parameter not set."
    shown = str(value).lower() if isinstance(value, bool) else value
    return f"{_TYPE_WORDS[kind]} value is: {shown}"


async def dump(remote: RemoteParameters, *, timeout: float | None = None) -> dict[str, Any]:
    """Every parameter of the remote node as a parameter file's mapping
    (``{fqn: {ros__parameters: {...}}}``, dotted names nested)."""
    listing = await remote.list(timeout=timeout)
    names = sorted(listing.names)
    values = await remote.get_many(names, timeout=timeout) if names else {}
    tree: dict[str, Any] = {}
    for name in names:
        value = values[name]
        if isinstance(value, bytes):
            value = list(value)
        here = tree
        *parents, leaf = name.split(".")
        for part in parents:
            here = here.setdefault(part, {})
        here[leaf] = value
    return {remote.target: {PARAMETERS_KEY: tree}}


async def load(
    remote: RemoteParameters, path: str, *, timeout: float | None = None
) -> list[tuple[str, SetResult]]:
    """Set the parameters a file gives the remote node; one ``(name, result)`` each."""
    values = load_parameter_file(path, remote.target)
    results = await remote.set_many(values, timeout=timeout) if values else []
    return list(zip(values, results, strict=True))


def describe_lines(descriptor: ParameterDescriptor) -> list[str]:
    """``ros2 param describe``'s block for one parameter."""
    kind = _TYPE_WORDS.get(descriptor.type, "not set").lower()
    lines = [f"Parameter name: {descriptor.name}", f"  Type: {kind}"]
    if descriptor.description:
        lines.append(f"  Description: {descriptor.description}")
    constraints: list[str] = []
    if descriptor.read_only:
        constraints.append("    Read only: true")
    if descriptor.dynamic_typing:
        constraints.append("    Dynamic typing: true")
    if descriptor.integer_range is not None:
        r = descriptor.integer_range
        constraints += [f"    Min value: {r.from_value}", f"    Max value: {r.to_value}"]
        if r.step:
            constraints.append(f"    Step: {r.step}")
    if descriptor.floating_point_range is not None:
        f = descriptor.floating_point_range
        constraints += [f"    Min value: {f.from_value}", f"    Max value: {f.to_value}"]
        if f.step:
            constraints.append(f"    Step: {f.step}")
    if descriptor.additional_constraints:
        constraints.append(f"    {descriptor.additional_constraints}")
    if constraints:
        lines += ["  Constraints:", *constraints]
    return lines
