"""Parameter services, ``/parameter_events`` and the remote parameter client.

Every running node serves ``<node>/list_parameters``, ``get_parameters``, ``set_parameters``,
``set_parameters_atomically``, ``describe_parameters`` and ``get_parameter_types`` as
rcl_interfaces defines them, backed by ``node.parameters``, and publishes each accepted change
on ``/parameter_events``. :class:`RemoteParameters` (``node.remote_parameters("/other")``)
reads and changes another node's parameters through those services.
"""

from __future__ import annotations

import builtins
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from aiorobo._errors import ParameterError, ServiceError
from aiorobo.params import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterEvent,
    ParameterList,
    ParameterStore,
    ParameterType,
    SetResult,
    normalize_value,
)
from aiorobo.qos import QoS

if TYPE_CHECKING:
    from aiorobo._service import Client
    from aiorobo._supervisor import Supervisor

__all__ = [
    "ClientFactory",
    "RemoteParameters",
    "descriptor_from_msg",
    "descriptor_to_msg",
    "from_parameter_value",
    "start_parameter_services",
    "to_parameter_value",
]

S = TypeVar("S")


class ClientFactory(Protocol):
    """What :class:`RemoteParameters` needs: a node (or its supervisor) that creates clients."""

    def create_client(
        self, srv_type: type[S], name: str, *, qos: QoS | int | None = None
    ) -> Client[S]:
        """A client of the service ``name``."""
        ...


#: ParameterType -> the ParameterValue field that holds such a value
_FIELD = {
    ParameterType.BOOL: "bool_value",
    ParameterType.INTEGER: "integer_value",
    ParameterType.DOUBLE: "double_value",
    ParameterType.STRING: "string_value",
    ParameterType.BYTE_ARRAY: "byte_array_value",
    ParameterType.BOOL_ARRAY: "bool_array_value",
    ParameterType.INTEGER_ARRAY: "integer_array_value",
    ParameterType.DOUBLE_ARRAY: "double_array_value",
    ParameterType.STRING_ARRAY: "string_array_value",
}


# -- conversions ---------------------------------------------------------------------------------


def to_parameter_value(value: object) -> Any:
    """A Python parameter value as ``rcl_interfaces/msg/ParameterValue`` (None: NOT_SET)."""
    from aiorobo._msgs.rcl_interfaces.msg import ParameterValue

    kind, stored = normalize_value(value)
    if kind is ParameterType.NOT_SET:
        return ParameterValue(type=0)
    fields: dict[str, Any] = {_FIELD[kind]: list(stored) if isinstance(stored, tuple) else stored}
    return ParameterValue(type=int(kind), **fields)


def from_parameter_value(msg: Any) -> object:
    """The Python value a ``ParameterValue`` holds (None for NOT_SET)."""
    try:
        kind = ParameterType(msg.type)
    except ValueError:
        raise ParameterError(f"unknown parameter type {msg.type}") from None
    if kind is ParameterType.NOT_SET:
        return None
    value = getattr(msg, _FIELD[kind])
    if kind is ParameterType.BYTE_ARRAY:
        return bytes(value.tobytes() if hasattr(value, "tobytes") else value)
    if kind.is_array:
        return value.tolist() if hasattr(value, "tolist") else list(value)
    return value


def descriptor_to_msg(descriptor: ParameterDescriptor) -> Any:
    """A :class:`~aiorobo.params.ParameterDescriptor` as the rcl_interfaces message."""
    from aiorobo._msgs.rcl_interfaces import msg

    ranges: dict[str, Any] = {}
    if descriptor.integer_range is not None:
        r = descriptor.integer_range
        ranges["integer_range"] = [
            msg.IntegerRange(from_value=r.from_value, to_value=r.to_value, step=r.step)
        ]
    if descriptor.floating_point_range is not None:
        f = descriptor.floating_point_range
        ranges["floating_point_range"] = [
            msg.FloatingPointRange(from_value=f.from_value, to_value=f.to_value, step=f.step)
        ]
    return msg.ParameterDescriptor(
        name=descriptor.name,
        type=int(descriptor.type),
        description=descriptor.description,
        additional_constraints=descriptor.additional_constraints,
        read_only=descriptor.read_only,
        dynamic_typing=descriptor.dynamic_typing,
        **ranges,
    )


def descriptor_from_msg(msg: Any) -> ParameterDescriptor:
    """The rcl_interfaces ``ParameterDescriptor`` message as a store descriptor."""
    int_range = fp_range = None
    if msg.integer_range:
        r = msg.integer_range[0]
        int_range = IntegerRange(int(r.from_value), int(r.to_value), int(r.step))
    if msg.floating_point_range:
        f = msg.floating_point_range[0]
        fp_range = FloatingPointRange(f.from_value, f.to_value, f.step)
    return ParameterDescriptor(
        name=msg.name,
        type=ParameterType(msg.type),
        description=msg.description,
        additional_constraints=msg.additional_constraints,
        read_only=msg.read_only,
        dynamic_typing=msg.dynamic_typing,
        integer_range=int_range,
        floating_point_range=fp_range,
    )


def _parameters(pairs: Iterable[tuple[str, object]]) -> list[Any]:
    from aiorobo._msgs.rcl_interfaces.msg import Parameter

    return [Parameter(name=name, value=to_parameter_value(value)) for name, value in pairs]


def _set_result(result: SetResult) -> Any:
    from aiorobo._msgs.rcl_interfaces.msg import SetParametersResult

    return SetParametersResult(successful=result.successful, reason=result.reason)


# -- the server side ---------------------------------------------------------------------------


def start_parameter_services(node: Supervisor, store: ParameterStore) -> None:
    """Serve the six parameter services of the node of ``node`` (its supervisor) backed by
    ``store``, and publish its ``/parameter_events``."""
    from aiorobo._msgs.rcl_interfaces import srv
    from aiorobo._msgs.rcl_interfaces.msg import ListParametersResult
    from aiorobo._msgs.rcl_interfaces.msg import ParameterEvent as EventMsg

    base = node.fqn
    qos = QoS.parameters()

    def list_parameters(request: Any) -> Any:
        found = store.list_parameters(list(request.prefixes), int(request.depth))
        result = ListParametersResult(names=list(found.names), prefixes=list(found.prefixes))
        return srv.ListParameters.Response(result=result)

    def get_parameters(request: Any) -> Any:
        values = [to_parameter_value(store.get_or(name)) for name in request.names]
        return srv.GetParameters.Response(values=values)

    def get_parameter_types(request: Any) -> Any:
        return srv.GetParameterTypes.Response(
            types=[int(store.type_of(name)) for name in request.names]
        )

    def describe_parameters(request: Any) -> Any:
        return srv.DescribeParameters.Response(
            descriptors=[descriptor_to_msg(store.describe(name)) for name in request.names]
        )

    def set_parameters(request: Any) -> Any:
        results = []
        for parameter in request.parameters:
            try:
                value = from_parameter_value(parameter.value)
            except ParameterError as error:
                results.append(_set_result(SetResult(False, str(error))))
                continue
            results.append(_set_result(store.set(parameter.name, value)))
        return srv.SetParameters.Response(results=results)

    def set_parameters_atomically(request: Any) -> Any:
        try:
            values = {p.name: from_parameter_value(p.value) for p in request.parameters}
        except ParameterError as error:
            return srv.SetParametersAtomically.Response(
                result=_set_result(SetResult(False, str(error)))
            )
        result = store.set_many(values, atomic=True)
        return srv.SetParametersAtomically.Response(result=_set_result(result))

    handlers = {
        "list_parameters": (srv.ListParameters, list_parameters),
        "get_parameters": (srv.GetParameters, get_parameters),
        "get_parameter_types": (srv.GetParameterTypes, get_parameter_types),
        "describe_parameters": (srv.DescribeParameters, describe_parameters),
        "set_parameters": (srv.SetParameters, set_parameters),
        "set_parameters_atomically": (srv.SetParametersAtomically, set_parameters_atomically),
    }
    for name, (srv_type, handler) in handlers.items():
        node.create_service(srv_type, f"{base}/{name}", handler, qos=qos)

    events = node.create_publisher(EventMsg, "/parameter_events", QoS.parameter_events())

    def publish(event: ParameterEvent) -> None:
        if events.closed:
            return
        msg = EventMsg(
            stamp=node.ros_clock.now(),
            node=event.node,
            new_parameters=_parameters(event.new),
            changed_parameters=_parameters(event.changed),
            deleted_parameters=_parameters((name, None) for name in event.deleted),
        )
        try:
            events.publish_nowait(msg)
        except Exception:
            node.logger.debug("could not publish a parameter event", exc_info=True)

    events.add_close_callback(store.subscribe(publish))


# -- the client side ---------------------------------------------------------------------------


class RemoteParameters:
    """Another node's parameters, reached through its parameter services.

    ``RemoteParameters(node, "/robot1/talker")`` or ``node.remote_parameters(...)``; every
    method takes ``timeout`` (seconds, None: no limit) and raises what a service call raises
    (ServiceTimeout, ServiceUnavailable, ServiceError).
    """

    def __init__(self, node: ClientFactory, target: str) -> None:
        self.node = node
        self.target = target if target.startswith("/") else f"/{target}"
        self._clients: dict[str, Client[Any]] = {}

    def _client(self, name: str, srv_type: Any) -> Client[Any]:
        client = self._clients.get(name)
        if client is None or client.closed:
            client = self.node.create_client(
                srv_type, f"{self.target}/{name}", qos=QoS.parameters()
            )
            self._clients[name] = client
        return client

    async def _call(self, name: str, srv_type: Any, request: Any, timeout: float | None) -> Any:
        client = self._client(name, srv_type)
        try:
            return await client.call(request, timeout=timeout)
        except ServiceError as error:
            if error.error_type.endswith("ParameterError"):
                raise ParameterError(f"{self.target}: {error.error_message}") from None
            raise

    async def get(self, name: str, *, timeout: float | None = None) -> object:
        """One parameter's value; ParameterError if it is undeclared or has no value."""
        value = (await self.get_many([name], timeout=timeout))[name]
        if value is None:
            raise ParameterError(f"parameter {name!r} is not set or not declared on {self.target}")
        return value

    async def get_many(
        self, names: Sequence[str], *, timeout: float | None = None
    ) -> dict[str, object]:
        """Values by name (None for parameters not declared or not set)."""
        from aiorobo._msgs.rcl_interfaces.srv import GetParameters

        response = await self._call(
            "get_parameters", GetParameters, GetParameters.Request(names=list(names)), timeout
        )
        values = [from_parameter_value(v) for v in response.values]
        if len(values) != len(names):
            raise ParameterError(f"{self.target} answered {len(values)} values for {len(names)}")
        return dict(zip(names, values, strict=True))

    async def set(self, name: str, value: object, *, timeout: float | None = None) -> None:
        """Set one parameter; ParameterError with the node's reason when it is rejected."""
        (result,) = await self.set_many({name: value}, timeout=timeout)
        if not result.successful:
            raise ParameterError(f"cannot set parameter {name!r} on {self.target}: {result.reason}")

    async def set_many(
        self, values: Mapping[str, object], *, timeout: float | None = None
    ) -> list[SetResult]:
        """Set several parameters one by one; one result each."""
        from aiorobo._msgs.rcl_interfaces.srv import SetParameters

        request = SetParameters.Request(parameters=_parameters(values.items()))
        response = await self._call("set_parameters", SetParameters, request, timeout)
        return [SetResult(r.successful, r.reason) for r in response.results]

    async def set_atomically(
        self, values: Mapping[str, object], *, timeout: float | None = None
    ) -> SetResult:
        """Set several parameters all or none."""
        from aiorobo._msgs.rcl_interfaces.srv import SetParametersAtomically

        request = SetParametersAtomically.Request(parameters=_parameters(values.items()))
        response = await self._call(
            "set_parameters_atomically", SetParametersAtomically, request, timeout
        )
        return SetResult(response.result.successful, response.result.reason)

    async def list(
        self, prefixes: Sequence[str] = (), depth: int = 0, *, timeout: float | None = None
    ) -> ParameterList:
        """Names (and their prefixes) under ``prefixes``, ``depth`` levels deep (0: all)."""
        from aiorobo._msgs.rcl_interfaces.srv import ListParameters

        request = ListParameters.Request(prefixes=list(prefixes), depth=depth)
        response = await self._call("list_parameters", ListParameters, request, timeout)
        return ParameterList(tuple(response.result.names), tuple(response.result.prefixes))

    async def describe(
        self, names: Sequence[str], *, timeout: float | None = None
    ) -> builtins.list[ParameterDescriptor]:
        """Descriptors of declared parameters (ParameterError if one is not declared)."""
        from aiorobo._msgs.rcl_interfaces.srv import DescribeParameters

        request = DescribeParameters.Request(names=list(names))
        response = await self._call("describe_parameters", DescribeParameters, request, timeout)
        return [descriptor_from_msg(d) for d in response.descriptors]

    async def types(
        self, names: Sequence[str], *, timeout: float | None = None
    ) -> builtins.list[ParameterType]:
        """The type of each named parameter (NOT_SET when undeclared)."""
        from aiorobo._msgs.rcl_interfaces.srv import GetParameterTypes

        request = GetParameterTypes.Request(names=list(names))
        response = await self._call("get_parameter_types", GetParameterTypes, request, timeout)
        return [ParameterType(int(t)) for t in response.types]
