"""Interface classes found beyond what aiorobo ships: on ``PYTHONPATH``, or from the graph.

:func:`get_interface_from_graph` returns the class of a type: the known one when there is one
(:func:`aiorobo.get_interface`), else a generated package importable from ``PYTHONPATH``
(``aiorobo interface generate``), else it asks a node of the graph that uses the type for its
description (``<node>/get_type_description``, as rcl serves it) and builds the class from the
interface files' text (or, if the node sends none, from the field list).
"""

from __future__ import annotations

import importlib
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from aiorobo._errors import AioroboError, InterfaceError

if TYPE_CHECKING:
    from aiorobo._node import Node

__all__ = ["find_interface", "get_interface_from_graph", "interface_from_description"]

_KINDS = ("msg", "srv", "action")
#: type ids of REP-2016 FieldType (primitives; +48 fixed array, +96 bounded, +144 unbounded)
_PRIMITIVES = {
    2: "int8",
    3: "uint8",
    4: "int16",
    5: "uint16",
    6: "int32",
    7: "uint32",
    8: "int64",
    9: "uint64",
    10: "float32",
    11: "float64",
    12: "float64",  # long double: no .msg spelling
    13: "char",
    14: "wchar",
    15: "bool",
    16: "byte",
    17: "string",
    18: "wstring",
    19: "string",  # fixed string
    20: "wstring",
    21: "string",  # bounded string
    22: "wstring",
}


def _canonical(type_name: str) -> str:
    """``pkg/kind/Name`` from ``pkg/kind/Name``, ``pkg/Name`` (a message) or the DDS spelling."""
    text = type_name.strip()
    if "::" in text:
        parts = [p for p in text.split("::") if p != "dds_"]
        text = "/".join((*parts[:2], parts[-1].removesuffix("_")))
    parts = text.split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and parts[1] in _KINDS:
        return text
    raise InterfaceError(f"invalid interface name {type_name!r}: expected 'pkg/msg/Name'")


def _importable(canonical: str) -> type[Any] | None:
    """The class from a generated package on ``PYTHONPATH`` (``pkg.msg.Name``), if any."""
    package, kind, short = canonical.split("/")
    try:
        module = importlib.import_module(f"{package}.{kind}")
    except ImportError:
        return None
    found = getattr(module, short, None)
    if isinstance(found, type) and getattr(found, "__ros_type__", None) == canonical:
        return found
    return None


def find_interface(type_name: str) -> type[Any] | None:
    """The class of ``type_name`` if this process has it: known (shipped, loaded, built) or
    importable from a generated package on ``PYTHONPATH``; else None."""
    from aiorobo._registry import get_interface, register_interfaces

    canonical = _canonical(type_name)
    try:
        return get_interface(canonical)
    except InterfaceError:
        pass
    found = _importable(canonical)
    if found is not None:
        register_interfaces({canonical: found})
    return found


def _field_text(field: Any) -> str:
    """One ``.msg`` line from a REP-2016 Field."""
    type_id = int(field.type.type_id)
    base_id, array = type_id % 48, type_id // 48
    if base_id == 1:
        base = field.type.nested_type_name
        pkg, _kind, short = base.split("/")
        base = f"{pkg}/{short}"
    else:
        base = _PRIMITIVES.get(base_id, "")
        if not base:
            raise InterfaceError(f"field {field.name!r} has an unknown type id {type_id}")
        if base_id in (21, 22):
            base += f"<={int(field.type.string_capacity)}"
    capacity = int(field.type.capacity)
    suffix = ("", f"[{capacity}]", f"[<={capacity}]", "[]")[array]
    default = f" {field.default_value}" if field.default_value else ""
    return f"{base}{suffix} {field.name}{default}"


def _described_sources(description: Any) -> dict[str, str]:
    """``{type name: .msg text}`` rebuilt from a TypeDescription (no comments, no constants)."""
    entries = [description.type_description, *description.referenced_type_descriptions]
    return {
        entry.type_name: "\n".join(_field_text(f) for f in entry.fields) + "\n" for entry in entries
    }


def interface_from_description(type_name: str, response: Any) -> type[Any]:
    """Build (and register) the class of ``type_name`` from a GetTypeDescription response."""
    from aiorobo._registry import get_interface, load_interfaces

    canonical = _canonical(type_name)
    files: dict[str, str] = {}
    for source in response.type_sources:
        if source.encoding in _KINDS and source.raw_file_contents:
            files[source.type_name] = source.raw_file_contents
    if not files or not any(_covers(name, canonical) for name in files):
        files = {
            name: text
            for name, text in _described_sources(response.type_description).items()
            if name.split("/")[1] == "msg"
        }
    unknown = {name: text for name, text in files.items() if not _known(name)}
    with tempfile.TemporaryDirectory(prefix="aiorobo-types-") as root:
        for name, text in unknown.items():
            package, kind, short = name.split("/")
            path = Path(root, package, kind, f"{short}.{kind}")
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
        if unknown:
            load_interfaces(root)
    try:
        return get_interface(canonical)
    except InterfaceError:
        raise InterfaceError(
            f"the description of {canonical} that the graph served does not define it"
        ) from None


def _covers(file: str, canonical: str) -> bool:
    return canonical == file or canonical.startswith(file + "_")


def _known(name: str) -> bool:
    try:
        return find_interface(name) is not None
    except InterfaceError:
        return False


def _providers(node: Node, canonical: str) -> list[tuple[str, str]]:
    """``(node fqn, type hash)`` of the graph's nodes that use the type."""
    found: dict[str, str] = {}
    for info in node.graph.nodes():
        fqn = info.fqn
        for endpoint in node.graph.endpoints_of_node(fqn):
            if endpoint.type_name == canonical and fqn != node.fqn:
                found.setdefault(fqn, endpoint.type_hash)
    return sorted(found.items())


async def get_interface_from_graph(
    node: Node, type_name: str, *, timeout: float = 5.0
) -> type[Any]:
    """The class of ``type_name``: known here, importable, or learned from the graph.

    Asks each node that publishes, subscribes, serves or calls the type for its description
    (``<node>/get_type_description``, up to ``timeout`` seconds each) and builds the class
    from it, registered for :func:`aiorobo.get_interface` from then on. Raises
    :class:`~aiorobo.InterfaceError` when no node can describe it.
    """
    from aiorobo._msgs.type_description_interfaces.srv import GetTypeDescription

    known = find_interface(type_name)
    if known is not None:
        return known
    canonical = _canonical(type_name)
    reasons: list[str] = []
    for fqn, type_hash in _providers(node, canonical):
        client = node.create_client(GetTypeDescription, f"{fqn}/get_type_description")
        try:
            request = GetTypeDescription.Request(
                type_name=canonical, type_hash=type_hash, include_type_sources=True
            )
            response = await client.call(request, timeout=timeout)
        except AioroboError as exc:
            reasons.append(f"{fqn}: {exc}")
            continue
        finally:
            client.close()
        if not response.successful:
            reasons.append(f"{fqn}: {response.failure_reason}")
            continue
        return interface_from_description(canonical, response)
    why = "; ".join(reasons) if reasons else "no node of the graph uses it"
    raise InterfaceError(
        f"unknown interface type {canonical!r}, and the graph cannot describe it ({why})"
    )
