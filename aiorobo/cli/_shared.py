"""Helpers the introspection command modules share: settling discovery, resolving names and
types with clear errors, waiting with a visible reason, and printing QoS and endpoints."""

from __future__ import annotations

from typing import Any

import anyio

from aiorobo import InterfaceError
from aiorobo.cli._common import CliError, CliTimeout, say
from aiorobo.graph import EndpointInfo
from aiorobo.qos import Durability, QoS, Reliability

__all__ = [
    "INTERFACE_PATH_VARIABLE",
    "endpoint_lines",
    "interface",
    "interface_on_graph",
    "load_user_interfaces",
    "matching_qos",
    "resolve",
    "settle",
    "types_of_topic",
    "wait_for",
]

#: discovery: wait until the graph is quiet this long, at most SETTLE_LIMIT seconds
SETTLE_QUIET = 0.3
SETTLE_LIMIT = 2.0


async def settle(node: Any) -> None:
    """Give a network transport time to discover the graph."""
    from aiorobo.tools.introspection import settle as settle_graph

    await settle_graph(node, quiet=SETTLE_QUIET, limit=SETTLE_LIMIT)


def resolve(node: Any, name: str) -> str:
    """A topic/service name as given on the command line, fully qualified."""
    try:
        return str(node.resolve_topic_name(name))
    except Exception as error:
        raise CliError(f"invalid name {name!r}: {error}") from None


def interface(type_name: str) -> Any:
    """The interface class of ``type_name``; one clear CliError when it is unknown."""
    from aiorobo import get_interface

    try:
        return get_interface(type_name)
    except InterfaceError as error:
        raise CliError(str(error)) from None


#: folders of the user's interface packages, separated like PATH
INTERFACE_PATH_VARIABLE = "AIOROBO_INTERFACE_PATH"


def load_user_interfaces(paths: list[str]) -> None:
    """Load the user's interface folders: ``--interfaces`` ones, then AIOROBO_INTERFACE_PATH's
    (a bad folder is one clear error line, exit code 2)."""
    import os

    from aiorobo import load_interfaces
    from aiorobo.cli._common import fail

    folders = [*paths, *os.environ.get(INTERFACE_PATH_VARIABLE, "").split(os.pathsep)]
    for folder in folders:
        if not folder.strip():
            continue
        try:
            load_interfaces(folder)
        except InterfaceError as error:
            fail(f"cannot load the interfaces in {folder}: {' '.join(str(error).split())}")


async def interface_on_graph(node: Any, type_name: str, timeout: float = 5.0) -> Any:
    """The interface class of ``type_name``: known here (shipped, ``--interfaces``, a generated
    package on PYTHONPATH), or else described by a node of the graph that uses it."""
    from aiorobo import get_interface_from_graph

    try:
        return await get_interface_from_graph(node, type_name, timeout=timeout)
    except InterfaceError as error:
        raise CliError(str(error)) from None


def types_of_topic(node: Any, topic: str) -> list[str]:
    """The types published or subscribed on ``topic`` (empty when the topic is unknown)."""
    return list(node.graph.topic_names_and_types().get(topic, []))


async def wait_for(
    what: str, check: Any, node: Any, timeout: float | None, *, quiet: bool = False
) -> None:
    """Wait until ``check()`` holds, saying ``waiting for <what>`` once; CliTimeout after
    ``timeout`` seconds."""
    if check():
        return
    if not quiet:
        say(f"waiting for {what}...")
    changes = node.graph.changes()
    try:
        with anyio.move_on_after(timeout):
            while not check():
                await anext(changes)
            return
    finally:
        await changes.aclose()
    raise CliTimeout(f"timed out after {timeout:g} s waiting for {what}")


def matching_qos(publishers: list[EndpointInfo], depth: int = 100) -> QoS:
    """A subscription QoS that matches every publisher: reliable and transient-local only when
    all of them are (as ``ros2 topic echo`` adapts)."""
    reliable = bool(publishers) and all(
        p.qos.reliability is Reliability.RELIABLE for p in publishers
    )
    latched = bool(publishers) and all(
        p.qos.durability is Durability.TRANSIENT_LOCAL for p in publishers
    )
    return QoS(
        depth=depth,
        reliability=Reliability.RELIABLE if reliable else Reliability.BEST_EFFORT,
        durability=Durability.TRANSIENT_LOCAL if latched else Durability.VOLATILE,
    )


def _duration(value: float | None) -> str:
    return "Infinite" if value is None else f"{value:g} s"


def qos_lines(qos: QoS, indent: str = "  ") -> list[str]:
    """A QoS profile as ``ros2 topic info -v`` prints it."""
    return [
        "QoS profile:",
        f"{indent}Reliability: {qos.reliability.name}",
        f"{indent}History (Depth): {qos.history.name} ({qos.depth})",
        f"{indent}Durability: {qos.durability.name}",
        f"{indent}Lifespan: {_duration(qos.lifespan)}",
        f"{indent}Deadline: {_duration(qos.deadline)}",
        f"{indent}Liveliness: {qos.liveliness.name}",
        f"{indent}Liveliness lease duration: {_duration(qos.liveliness_lease_duration)}",
    ]


def endpoint_lines(endpoint: EndpointInfo) -> list[str]:
    """One endpoint in ``ros2 topic info -v`` form."""
    return [
        f"Node name: {endpoint.node_name}",
        f"Node namespace: {endpoint.node_namespace}",
        f"Topic type: {endpoint.type_name}",
        f"Topic type hash: {endpoint.type_hash or 'unknown'}",
        f"Endpoint type: {endpoint.kind.name}",
        f"GID: {'.'.join(f'{b:02x}' for b in endpoint.gid)}",
        *qos_lines(endpoint.qos),
        "",
    ]
