"""``~/get_type_description``: every node describes the types it uses, as rcl does (Jazzy).

A running node serves ``<node>/get_type_description``
(``type_description_interfaces/srv/GetTypeDescription``) for every type it publishes,
subscribes, serves or calls, users' own interfaces included: the REP-2016 type description
(the one RIHS01 hashes, with default values) and, when asked, the ``.msg``/``.srv``/``.action``
text of each type it refers to, so that a tool on another machine can build the class
(:func:`aiorobo.get_interface_from_graph`).
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

from aiorobo import idl
from aiorobo._errors import AioroboError
from aiorobo.qos import QoS

if TYPE_CHECKING:
    from aiorobo._supervisor import Supervisor

__all__ = ["SERVICE_NAME", "describe", "start_type_description_service", "type_sources"]

#: the service's name, relative to the node (rcl's ``~/get_type_description``)
SERVICE_NAME = "get_type_description"
_KINDS = ("msg", "srv", "action")
_DERIVED = (
    "_Request",
    "_Response",
    "_Event",
    "_Goal",
    "_Result",
    "_Feedback",
    "_SendGoal",
    "_GetResult",
    "_FeedbackMessage",
)


def _spec_of(name: str) -> idl.Spec:
    from aiorobo._registry import get_interface

    spec: idl.Spec = get_interface(name).__ros_spec__
    return spec


def _plain(type_name: str) -> dict[str, Any]:
    """The type description as RIHS01 hashes it (no default values)."""
    plain: dict[str, Any] = json.loads(idl.type_description_json(type_name, _spec_of))
    return plain


def _defaults(name: str) -> dict[str, str]:
    """Field name -> default value text of a message spec (rcl serves them; hashes do not)."""
    spec = _spec_of(name)
    if not isinstance(spec, idl.MessageSpec):
        return {}
    return {field.name: field.default_text for field in spec.fields}


def describe(type_name: str) -> Any:
    """The ``type_description_interfaces/msg/TypeDescription`` of ``type_name``."""
    from aiorobo._msgs.type_description_interfaces.msg import (
        Field,
        FieldType,
        IndividualTypeDescription,
        TypeDescription,
    )

    plain = _plain(type_name)

    def individual(entry: Any) -> Any:
        defaults = _defaults(entry["type_name"])
        return IndividualTypeDescription(
            type_name=entry["type_name"],
            fields=[
                Field(
                    name=f["name"],
                    type=FieldType(**f["type"]),
                    default_value=defaults.get(f["name"], ""),
                )
                for f in entry["fields"]
            ],
        )

    return TypeDescription(
        type_description=individual(plain["type_description"]),
        referenced_type_descriptions=[individual(e) for e in plain["referenced_type_descriptions"]],
    )


def _file_of(name: str) -> str:
    """The interface file a type comes from: ``pkg/srv/T`` for ``pkg/srv/T_Request``."""
    package, kind, short = name.split("/")
    if kind != "msg":
        for suffix in _DERIVED:
            if short.endswith(suffix):
                return f"{package}/{kind}/{short.removesuffix(suffix)}"
    return name


def type_sources(type_name: str) -> list[Any]:
    """``TypeSource`` messages (file text) of ``type_name`` and every type it refers to, one
    per interface file (a service's request and response come with its ``.srv``)."""
    from aiorobo._msgs.type_description_interfaces.msg import TypeSource

    plain = _plain(type_name)
    names = [plain["type_description"]["type_name"]]
    names += [e["type_name"] for e in plain["referenced_type_descriptions"]]
    sources: dict[str, Any] = {}
    for name in names:
        file = _file_of(name)
        if file in sources:
            continue
        try:
            spec = _spec_of(file)
        except AioroboError:
            continue
        text = getattr(spec, "source", "")
        if text:
            encoding = file.split("/")[1]
            sources[file] = TypeSource(type_name=file, encoding=encoding, raw_file_contents=text)
    return list(sources.values())


def _types_of(node: Supervisor) -> set[str]:
    """Every type name the node's endpoints use (actions by their derived types)."""
    return {e.info.type_name for e in node.endpoints if e.info.type_name}


def start_type_description_service(node: Supervisor) -> None:
    """Serve ``<node>/get_type_description`` (called by the node when it starts)."""
    from aiorobo._msgs.type_description_interfaces.srv import GetTypeDescription

    Response = GetTypeDescription.Response

    def handle(request: Any) -> Any:
        name = request.type_name
        if name not in _types_of(node):
            return Response(
                successful=False,
                failure_reason=f"node {node.fqn} uses no type {name!r}",
            )
        try:
            description = describe(name)
            own_hash = idl.type_hash(name, _spec_of)
            sources = type_sources(name) if request.include_type_sources else []
        except AioroboError as exc:
            return Response(successful=False, failure_reason=str(exc))
        if request.type_hash and request.type_hash != own_hash:
            return Response(
                successful=False,
                failure_reason=f"type hash mismatch: {name} is {own_hash} here, "
                f"not {request.type_hash}",
            )
        return Response(successful=True, type_description=description, type_sources=sources)

    node.create_service(GetTypeDescription, f"~/{SERVICE_NAME}", handle, qos=QoS.services_default())
