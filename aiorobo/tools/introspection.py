"""What ``aiorobo topic | service | action | node`` show, as plain functions over a node's view
of the graph (no printing here).

Actions appear in the graph as rcl_action's services and topics under ``<name>/_action/``;
:func:`action_names_and_types` folds them back into action names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import anyio

from aiorobo.graph import EndpointInfo, EndpointKind
from aiorobo.tools.graph_render import hidden_name

if TYPE_CHECKING:
    from aiorobo import Node

__all__ = [
    "ACTION_MARK",
    "NodeEndpoints",
    "action_names_and_types",
    "find_by_type",
    "node_endpoints",
    "node_names",
    "service_names_and_types",
    "settle",
    "topic_names_and_types",
]

ACTION_MARK = "/_action/"
_SEND_GOAL = "/_action/send_goal"


def node_names(node: Node, *, include_hidden: bool = False) -> list[str]:
    """Fully qualified names of the nodes in the graph (hidden ``_`` names left out)."""
    return sorted(
        {fqn for fqn in node.graph.node_names() if include_hidden or not hidden_name(fqn)}
    )


def topic_names_and_types(node: Node, *, include_hidden: bool = False) -> dict[str, list[str]]:
    """``{topic: [types]}`` (action internals and hidden topics left out unless asked)."""
    return {
        name: types
        for name, types in node.graph.topic_names_and_types().items()
        if include_hidden or not hidden_name(name)
    }


def service_names_and_types(node: Node, *, include_hidden: bool = False) -> dict[str, list[str]]:
    """``{service: [types]}`` over servers and clients (action internals left out)."""
    return {
        name: types
        for name, types in node.graph.service_names_and_types().items()
        if include_hidden or not hidden_name(name)
    }


def _action_type(service_type: str) -> str:
    return service_type.removesuffix("_SendGoal")


def action_names_and_types(node: Node) -> dict[str, list[str]]:
    """``{action: [types]}`` from the ``<action>/_action/send_goal`` services."""
    found: dict[str, set[str]] = {}
    for name, types in node.graph.service_names_and_types().items():
        if name.endswith(_SEND_GOAL):
            action = name.removesuffix(_SEND_GOAL)
            found.setdefault(action, set()).update(_action_type(t) for t in types)
    return {name: sorted(types) for name, types in sorted(found.items())}


def action_servers_and_clients(
    node: Node, action: str
) -> tuple[list[EndpointInfo], list[EndpointInfo]]:
    """The send_goal servers and clients of ``action`` (one per action server / client)."""
    name = node.resolve_topic_name(action) + _SEND_GOAL
    graph = node.graph
    servers = graph.services(name)
    clients = [
        e
        for n in graph.nodes()
        for e in graph.endpoints_of_node(n.fqn)
        if e.kind is EndpointKind.CLIENT and e.name == name
    ]
    return servers, clients


def find_by_type(names_and_types: dict[str, list[str]], type_name: str) -> list[str]:
    """The names whose types include ``type_name`` (``pkg/msg/T`` or ``pkg/T``)."""
    wanted = {type_name}
    parts = type_name.split("/")
    if len(parts) == 2:
        wanted = {f"{parts[0]}/{kind}/{parts[1]}" for kind in ("msg", "srv", "action")}
    return [name for name, types in names_and_types.items() if wanted & set(types)]


@dataclass(slots=True)
class NodeEndpoints:
    """What ``node info`` lists: each endpoint kind as ``{name: [types]}``."""

    publishers: dict[str, list[str]] = field(default_factory=dict)
    subscribers: dict[str, list[str]] = field(default_factory=dict)
    service_servers: dict[str, list[str]] = field(default_factory=dict)
    service_clients: dict[str, list[str]] = field(default_factory=dict)
    action_servers: dict[str, list[str]] = field(default_factory=dict)
    action_clients: dict[str, list[str]] = field(default_factory=dict)


def node_endpoints(node: Node, fqn: str) -> NodeEndpoints:
    """The endpoints of the node ``fqn``, grouped as ``ros2 node info`` groups them."""
    result = NodeEndpoints()
    for e in node.graph.endpoints_of_node(fqn):
        if ACTION_MARK in e.name:
            if e.name.endswith(_SEND_GOAL):
                action = e.name.removesuffix(_SEND_GOAL)
                kind_map = (
                    result.action_servers
                    if e.kind is EndpointKind.SERVICE
                    else result.action_clients
                )
                kind_map.setdefault(action, []).append(_action_type(e.type_name))
            continue
        target = {
            EndpointKind.PUBLISHER: result.publishers,
            EndpointKind.SUBSCRIPTION: result.subscribers,
            EndpointKind.SERVICE: result.service_servers,
            EndpointKind.CLIENT: result.service_clients,
        }[e.kind]
        types = target.setdefault(e.name, [])
        if e.type_name and e.type_name not in types:
            types.append(e.type_name)
    for group in (
        result.publishers,
        result.subscribers,
        result.service_servers,
        result.service_clients,
        result.action_servers,
        result.action_clients,
    ):
        items = sorted(group.items())
        group.clear()
        group.update((name, sorted(set(types))) for name, types in items)
    return result


async def settle(node: Node, *, quiet: float = 0.2, limit: float = 1.0) -> None:
    """Wait until the graph has not changed for ``quiet`` seconds (at most ``limit``): time
    for discovery on a network transport. Returns at once on an in-process transport."""
    if node.context.transport.name.startswith("memory") or limit <= 0:
        return
    changes = node.graph.changes()
    with anyio.move_on_after(limit):
        while True:
            with anyio.move_on_after(quiet) as scope:
                await anext(changes)
            if scope.cancelled_caught:
                break
    await changes.aclose()  # type: ignore[attr-defined]
