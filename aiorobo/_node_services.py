"""The service and action side of :class:`~aiorobo.Node` (a mixin), kept apart from topics."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from collections.abc import Callable

    from aiorobo._node import _Declaration


class ServicesMixin:
    """Services, clients, action servers and action clients of a node."""

    def _realize_extra(self, declaration: _Declaration) -> Callable[[], None] | None:
        """Create what a service/action decorator declared; None if the kind is not ours."""
        return None

    def _start_builtin_services(self) -> None:
        """Create the services every node has (parameters, logger levels) once it runs."""

    def _extra_repr(self) -> str:
        return ""

    def _services_state(self) -> dict[str, Any]:
        return {}
