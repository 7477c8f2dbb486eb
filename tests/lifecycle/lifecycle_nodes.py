"""Managed nodes that the cross-process tests run with ``aiorobo run``.

``chain``: ``/map``, ``/planner`` and ``/controller``; the node named by the ``fail``
parameter fails its ``on_configure`` with a reason. Each hook prints what it does, so that a
test can see the order in which the manager drove them.
"""

from __future__ import annotations

import aiorobo
from aiorobo.lifecycle import LifecycleNode


def _managed(name: str, args: list[str] | None) -> LifecycleNode:
    node = LifecycleNode(name, args=args)
    failing = node.declare_parameter("fail", "")

    @node.on_configure
    async def configure() -> None:
        if failing == name:
            raise aiorobo.TransitionFailed(f"{name} has no map file")
        print(f"configure {name}", flush=True)

    @node.on_activate
    async def activate() -> None:
        print(f"activate {name}", flush=True)

    @node.on_deactivate
    async def deactivate() -> None:
        print(f"deactivate {name}", flush=True)

    return node


def chain(args: list[str] | None = None) -> list[LifecycleNode]:
    """Three managed nodes in one process."""
    return [_managed(name, args) for name in ("map", "planner", "controller")]


def camera(args: list[str] | None = None) -> LifecycleNode:
    """One managed node, ``/camera``."""
    return _managed("camera", args)
