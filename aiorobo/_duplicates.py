"""One warning, as ``ros2`` gives, when names that should be unique are not: another node of
the same fully qualified name in the graph, or another server of a service or an action that
this node serves (each request or goal may then reach either server)."""

from __future__ import annotations

import logging
from collections import Counter
from typing import TYPE_CHECKING, Any, Protocol

from aiorobo.transport._graph import EndpointKind

if TYPE_CHECKING:
    from aiorobo.graph import Graph

__all__ = ["DuplicateWarnings", "WatchedNode"]


class WatchedNode(Protocol):
    """What the duplicate check reads of its node."""

    @property
    def running(self) -> bool:
        """True while the node runs."""
        ...

    @property
    def graph(self) -> Graph:
        """The graph as the node sees it."""
        ...

    @property
    def fqn(self) -> str:
        """The node's fully qualified name."""
        ...

    @property
    def logger(self) -> logging.Logger:
        """Where the warnings go."""
        ...


_ACTION_MARK = "/_action/"
_SEND_GOAL = "/_action/send_goal"


class DuplicateWarnings:
    """Checks the graph of ``node`` on every change and warns once per duplicated name."""

    def __init__(self, node: WatchedNode) -> None:
        self.node = node
        self.warned: set[str] = set()

    def check(self, _event: Any = None) -> None:
        """Look for duplicates now (a graph listener: called on each change)."""
        node = self.node
        if not node.running:
            return
        graph = node.graph
        fqn = node.fqn
        if fqn not in self.warned and Counter(graph.node_names())[fqn] > 1:
            self.warned.add(fqn)
            node.logger.warning(
                "there are nodes in the graph that share the exact name %s: tools and "
                "remote calls cannot tell them apart",
                fqn,
            )
        private = f"{fqn}/"
        for endpoint in graph.endpoints_of_node(fqn):
            name = endpoint.name
            if endpoint.kind is not EndpointKind.SERVICE or name in self.warned:
                continue
            if name.startswith(private) or (_ACTION_MARK in name and not name.endswith(_SEND_GOAL)):
                continue  # a node's own services (named above), an action's other services
            servers = graph.services(name)
            if len(servers) > 1:
                self.warned.add(name)
                what, shown = "service", name
                if name.endswith(_SEND_GOAL):
                    what, shown = "action", name.removesuffix(_SEND_GOAL)
                others = ", ".join(sorted({s.node_fqn for s in servers}))
                node.logger.warning(
                    "%d servers of the %s %s (nodes %s): each %s may reach any of them",
                    len(servers),
                    what,
                    shown,
                    others,
                    "goal" if what == "action" else "request",
                )
