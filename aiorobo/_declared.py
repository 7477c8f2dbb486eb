"""Endpoints created before their node starts (the rclpy habit of ``create_publisher`` in a
node class's ``__init__``).

Such an endpoint is returned at once, as an object of its final class that is not built yet; the
node builds it when it starts, before any handler runs, with the names and arguments as they
resolve then (so remaps given to ``aiorobo run`` apply). Until then, using it raises
:class:`~aiorobo.NotStartedError`, which says what to do.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

from aiorobo._errors import NotStartedError

__all__ = ["BuiltWhenNodeStarts", "mark_built", "mark_unbuilt"]

_NODE_KEY = "_declared_before_start_on"


class _Named(Protocol):
    @property
    def fqn(self) -> str: ...


class BuiltWhenNodeStarts:
    """Base of endpoint classes: an unbuilt endpoint answers every attribute with
    :class:`~aiorobo.NotStartedError` instead of a bare AttributeError."""

    if not TYPE_CHECKING:  # only reached for attributes that do not exist

        def __getattr__(self, name: str) -> Any:
            node = vars(self).get(_NODE_KEY)
            if node is None or name.startswith("__"):
                raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
            raise NotStartedError(
                f"this {type(self).__name__} was created before node {node.fqn} started; it "
                "works once the node runs (`async with node:`, `await node.start()` or "
                "`aiorobo.run(node)`)"
            )


def mark_unbuilt(endpoint: object, node: _Named) -> None:
    """Make ``endpoint`` (not built yet) report that ``node`` has not started."""
    vars(endpoint)[_NODE_KEY] = node


def mark_built(endpoint: object) -> None:
    """``endpoint`` has been built: attribute errors are ordinary again."""
    vars(endpoint).pop(_NODE_KEY, None)
