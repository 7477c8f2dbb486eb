"""The service and action side of :class:`~aiorobo.Node` (a mixin), kept apart from topics.

Besides user services and clients, a running node serves what every rclpy node serves: its
parameter services (``<node>/get_parameters`` ...), ``/parameter_events``, ``/rosout`` and the
logger-level services. ``Node(..., parameter_services=False)`` (an ``_enable_builtin_services``
attribute of False) switches them off.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypeVar, cast

from aiorobo.qos import QoS, as_qos

if TYPE_CHECKING:
    from collections.abc import Callable

    from aiorobo._node import Node, _Declaration
    from aiorobo._param_services import RemoteParameters
    from aiorobo._service import Client, ServiceHandler, ServiceServer

S = TypeVar("S")
F = TypeVar("F", bound="Callable[..., Any]")

#: Requests a server handles at once unless ``concurrency=`` says otherwise.
DEFAULT_CONCURRENCY = 16


def _service_qos(qos: QoS | int | None) -> QoS:
    return QoS.services_default() if qos is None else as_qos(qos)


class ServicesMixin:
    """Services, clients, action servers and action clients of a node."""

    def _as_node(self) -> Node:
        return cast("Node", self)

    # -- services ----------------------------------------------------------------------------

    def service(
        self,
        srv_type: type[S],
        name: str,
        *,
        qos: QoS | int | None = None,
        concurrency: int = DEFAULT_CONCURRENCY,
    ) -> Callable[[F], F]:
        """Decorate ``async def handler(request) -> Response`` to serve ``name`` once the node
        runs (see :meth:`create_service`). Returns the function unchanged."""
        return self._as_node()._declare("service", (srv_type, name, qos, concurrency))

    def create_service(
        self,
        srv_type: type[S],
        name: str,
        handler: ServiceHandler,
        *,
        qos: QoS | int | None = None,
        concurrency: int = DEFAULT_CONCURRENCY,
    ) -> ServiceServer[S]:
        """Serve ``name`` with ``handler(request) -> Response`` (async, or sync run on the loop).

        At most ``concurrency`` requests (default 16) are handled at once; up to the QoS depth
        (default 10) more wait in a queue, and beyond that callers get ServiceUnavailable
        ("busy"). A handler that raises sends the caller a ServiceError; the server goes on.
        """
        from aiorobo._service import ServiceServer

        node = self._as_node()
        node._require_running()
        server: ServiceServer[S] = ServiceServer(
            node, srv_type, node.resolve_topic_name(name), handler, _service_qos(qos), concurrency
        )
        node._endpoints.append(server)
        return server

    def create_client(
        self, srv_type: type[S], name: str, *, qos: QoS | int | None = None
    ) -> Client[S]:
        """A client of ``name``: ``await client.call(request, timeout=...)``."""
        from aiorobo._service import Client

        node = self._as_node()
        node._require_running()
        client: Client[S] = Client(node, srv_type, node.resolve_topic_name(name), _service_qos(qos))
        node._endpoints.append(client)
        return client

    def remote_parameters(self, node_name: str) -> RemoteParameters:
        """The parameters of another node (``"/robot1/talker"``) through its parameter
        services: ``await remote.get("x")``, ``set``, ``list``, ``describe``."""
        from aiorobo._param_services import RemoteParameters

        return RemoteParameters(self._as_node(), node_name)

    # -- node hooks --------------------------------------------------------------------------

    def _realize_extra(self, declaration: _Declaration) -> Callable[[], None] | None:
        """Create what a service/action decorator declared; None if the kind is not ours."""
        if declaration.kind == "service":
            srv_type, name, qos, concurrency = declaration.args
            self.create_service(srv_type, name, declaration.fn, qos=qos, concurrency=concurrency)
            return lambda: None
        return None

    def _start_builtin_services(self) -> None:
        """Create the services every node has (parameters, logger levels) once it runs."""
        if not getattr(self, "_enable_builtin_services", True):
            return
        from aiorobo._param_services import start_parameter_services
        from aiorobo._rosout import start_rosout

        node = self._as_node()
        start_parameter_services(node)
        start_rosout(node)

    def _services_state(self) -> dict[str, Any]:
        """Sizes of the internal tables of every service and client (for leak tests)."""
        from aiorobo._service import Client, ServiceServer

        state: dict[str, Any] = {}
        for endpoint in self._as_node()._endpoints:
            if isinstance(endpoint, ServiceServer | Client):
                key = f"{endpoint.kind.value} {endpoint.info.name}"
                state[key] = endpoint._state()
        return state
