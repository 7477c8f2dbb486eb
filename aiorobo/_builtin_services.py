"""What every node serves, as every rclpy node does: its parameter services
(``<node>/get_parameters`` ...), ``/parameter_events``, ``/rosout``, the logger-level
services and ``<node>/get_type_description``. ``Node(..., parameter_services=False)``
switches them off.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from aiorobo._supervisor import Supervisor
    from aiorobo.params import ParameterStore

__all__ = ["BuiltinServices"]


class BuiltinServices:
    """Starts a node's built-in services when the node starts (they close with the node)."""

    def __init__(self, supervisor: Supervisor, enabled: bool = True) -> None:
        self.supervisor = supervisor
        #: False: the node serves nothing it was not asked to
        self.enabled = enabled

    def start(self, parameters: ParameterStore) -> None:
        """Create the parameter services (backed by ``parameters``), ``/parameter_events``,
        ``/rosout`` and the logger-level services of the running node."""
        if not self.enabled:
            return
        from aiorobo._rosout import start_rosout
        from aiorobo._type_description import start_type_description_service
        from aiorobo.params._services import start_parameter_services

        start_parameter_services(self.supervisor, parameters)
        start_rosout(self.supervisor)
        start_type_description_service(self.supervisor)
