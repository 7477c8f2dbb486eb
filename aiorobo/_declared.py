"""Endpoints created before their node starts (the rclpy habit of ``create_publisher`` in a
node class's ``__init__``).

Such an endpoint is returned at once, not built yet: an instance of a subclass of its final
class that answers every attribute with :class:`~aiorobo.NotStartedError`, which says what to
do. The node builds it when it starts, before any handler runs, with the names and arguments
as they resolve then (so remaps given to ``aiorobo run`` apply), and the object becomes an
instance of its final class. The endpoint classes themselves define no ``__getattr__``, which
would slow every attribute access on their hot paths.
"""

from __future__ import annotations

from typing import Any, Protocol, TypeVar

from aiorobo._errors import NotStartedError

__all__ = ["build_into", "unbuilt"]

T = TypeVar("T")
_NODE_KEY = "_declared_before_start_on"
_SHELLS: dict[type, type] = {}


class _Named(Protocol):
    @property
    def fqn(self) -> str: ...


def _not_started(self: object, name: str) -> Any:
    node = vars(self).get(_NODE_KEY)
    if node is None or name.startswith("__"):
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
    raise NotStartedError(
        f"this {type(self).__name__} was created before node {node.fqn} started; it works "
        "once the node runs (`async with node:`, `await node.start()` or `aiorobo.run(node)`)"
    )


def _shell_of(cls: type) -> type:
    shell = _SHELLS.get(cls)
    if shell is None:
        namespace = {"__getattr__": _not_started, "__module__": cls.__module__}
        namespace["__qualname__"] = cls.__qualname__
        shell = _SHELLS[cls] = type(cls.__name__, (cls,), namespace)
    return shell


def unbuilt(cls: type[T], node: _Named) -> T:
    """An instance of ``cls`` not built yet (its ``__init__`` not run), that reports that
    ``node`` has not started when used."""
    shell: Any = _shell_of(cls)
    endpoint: T = shell.__new__(shell)
    vars(endpoint)[_NODE_KEY] = node
    return endpoint


def build_into(endpoint: T, cls: type[T], *args: Any, **options: Any) -> None:
    """Build ``endpoint`` (from :func:`unbuilt`) as a ``cls``: ``cls.__init__`` runs on it and
    it becomes an instance of ``cls`` itself."""
    vars(endpoint).pop(_NODE_KEY, None)
    endpoint.__class__ = cls
    cls.__init__(endpoint, *args, **options)  # type: ignore[misc]
