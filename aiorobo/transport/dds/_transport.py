"""The DDS transport: ROS 2 graphs that run on DDS, in rmw_cyclonedds_cpp's mapping.

One participant per context (USER_DATA ``enclave=/;``), one DDS publisher and subscriber for
all its endpoints; topics are created once per name. The graph comes from DDS discovery and
``ros_discovery_info`` (:mod:`._discovery`); DDS itself matches endpoints, by its own QoS
rules (:data:`~aiorobo.transport.DDS_RULES`: a BEST_EFFORT writer does not match a RELIABLE
reader, VOLATILE does not serve TRANSIENT_LOCAL), and reports matches and incompatibilities
through listeners. Cyclone's threads only queue work for the loop (:mod:`._loop`).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from typing import Any

from cyclonedds.pub import Publisher
from cyclonedds.sub import Subscriber
from cyclonedds.topic import Topic

from aiorobo._errors import ClosedError, InterfaceError, TransportError
from aiorobo.events import EndpointInfo, EndpointKind, NodeInfo
from aiorobo.transport import (
    DDS_RULES,
    ClientLink,
    Codec,
    EndpointSpec,
    PublisherLink,
    RequestHandler,
    ServiceLink,
    Sink,
    SubscriptionLink,
    Transport,
)
from aiorobo.transport._graph import GraphEvent
from aiorobo.transport.dds._config import discovery_range, domain_config, static_peers
from aiorobo.transport.dds._loop import LoopCaller
from aiorobo.transport.dds._types import topic_type

__all__ = ["DdsTransport"]

#: what rosidl writes for a type without a hash
UNSET_HASH = "RIHS00_" + "0" * 64


def _interface(type_name: str) -> Any:
    from aiorobo._registry import get_interface

    return get_interface(type_name)


class DdsTransport(Transport):
    """Nodes on a DDS domain, among ROS 2 nodes on rmw_cyclonedds or rmw_fastrtps
    (``Context(transport="dds")``).

    Options: ``domain_id`` (else ``ROS_DOMAIN_ID``, 0), ``discovery_range`` (else
    ``ROS_AUTOMATIC_DISCOVERY_RANGE``, else ``LOCALHOST``), ``static_peers`` (else
    ``ROS_STATIC_PEERS``), ``config`` (Cyclone XML or a ``file://`` URI, else
    ``CYCLONEDDS_URI``; applied after aiorobo's discovery fragment), ``lease`` (seconds after
    which a participant that stopped answering leaves the graph and its endpoints unmatch:
    Cyclone's 10 s by default), ``enclave``, ``busy_poll`` (seconds a subscription's loop
    keeps polling its DDS reader for the next sample after one arrived, 0: lower latency for
    request/reply traffic, a busy core while it polls; as on Zenoh).
    """

    name = "dds"
    serializes = True
    rules = DDS_RULES

    def __init__(
        self,
        domain_id: int = 0,
        *,
        discovery_range: str | None = None,
        static_peers: Sequence[str] | None = None,
        config: str | None = None,
        lease: float | None = None,
        enclave: str = "/",
        busy_poll: float = 0.0,
    ) -> None:
        super().__init__()
        self.domain_id = int(domain_id)
        if not 0.0 <= busy_poll <= 1.0:
            raise TransportError(f"busy_poll must be 0 to 1 seconds, not {busy_poll!r}")
        self.busy_poll = float(busy_poll)
        if not 0 <= self.domain_id <= 232:
            raise TransportError(f"a DDS domain id is 0 to 232, not {domain_id!r}")
        self.enclave = enclave
        user = config if config is not None else os.environ.get("CYCLONEDDS_URI") or None
        self.config = domain_config(
            range_=_range(discovery_range),
            peers=_peers(static_peers),
            lease=lease,
            user_config=user,
        )
        self.closed = False
        self._participant: Any = None
        self._topics: dict[str, Topic[Any]] = {}
        self._locals: dict[bytes, tuple[Any, EndpointInfo, bool]] = {}
        self._nodes: dict[object, NodeInfo] = {}
        self.discovery: Any = None
        self.errors: Any = None
        self.caller: LoopCaller

    # -- lifecycle ---------------------------------------------------------------------------

    @property
    def participant(self) -> Any:
        """The open DDS participant."""
        if self._participant is None:
            raise ClosedError("the DDS transport is not started (or already closed)")
        return self._participant

    async def start(self) -> None:
        from aiorobo.transport.dds._discovery import Discovery
        from aiorobo.transport.dds._participant import open_participant
        from aiorobo.transport.dds._services import ErrorChannel

        self.caller = LoopCaller()
        try:
            self._participant = open_participant(self.domain_id, self.config, self.enclave)
        except BaseException:
            self.caller.release()
            raise
        self.participant_gid = bytes(self._participant.guid.bytes)
        self.dds_publisher = Publisher(self._participant)
        self.dds_subscriber = Subscriber(self._participant)
        self.discovery = Discovery(self)
        self.errors = ErrorChannel(self)
        self.discovery.publish()

    async def aclose(self) -> None:
        from aiorobo.transport.dds._participant import close_participant

        if self.closed or self._participant is None:
            self.closed = True
            return
        self.closed = True
        for link, _info, _writer in list(self._locals.values()):
            link.close()
        self.caller.close()
        participant, self._participant = self._participant, None
        self._topics.clear()
        close_participant(self.domain_id, participant)
        self.caller.release()  # no listener of the participant's runs any more

    # -- what endpoints use --------------------------------------------------------------------

    def topic(self, name: str, definition: Any, *, header: bool = False) -> Topic[Any]:
        """The DDS topic ``name`` of the type ``definition`` describes (an :mod:`aiorobo.idl`
        spec; created once per participant)."""
        cls = topic_type(definition, header=header)
        key = name
        found = self._topics.get(key)
        if found is not None:
            if found.data_type is not cls:
                raise InterfaceError(
                    f"the DDS topic {name} already carries another type in this context"
                )
            return found
        topic = self._topics[key] = Topic(self.participant, name, cls)
        return topic

    def type_hash(self, info: EndpointInfo, codec: Codec) -> str:
        """The RIHS01 hash an endpoint announces in USER_DATA."""
        found = codec.type_hash
        if found.startswith("RIHS01_"):
            return found
        return info.type_hash or UNSET_HASH

    def register(self, link: Any, spec: EndpointSpec, gid: bytes, *, writer: bool) -> EndpointInfo:
        """Put a local endpoint with DDS GUID ``gid`` in the graph (and announce it)."""
        info = dataclasses.replace(spec.info, gid=gid)
        self._locals[gid] = (link, info, writer)
        self.graph.add_endpoint(info)
        self.discovery.changed()
        return info

    def register_half(self, gid: bytes, info: EndpointInfo, *, writer: bool) -> None:
        """Announce the second DDS entity of a service or client (not a graph entity)."""
        self._locals[gid] = (None, info, writer)
        self.discovery.changed()

    def withdraw(self, gid: bytes) -> bool:
        """Take a local endpoint out of the graph; False if it was withdrawn already."""
        found = self._locals.pop(gid, None)
        if found is None:
            return False
        if found[0] is not None:
            self.graph.remove_endpoint(gid)
        if not self.closed:
            self.discovery.changed()
        return True

    def local_nodes(self) -> list[tuple[NodeInfo, list[bytes], list[bytes]]]:
        """This participant's nodes with the GIDs of their readers and writers."""
        result = []
        for node in self._nodes.values():
            readers = [g for g, (_, i, w) in self._locals.items() if _owned(i, node) and not w]
            writers = [g for g, (_, i, w) in self._locals.items() if _owned(i, node) and w]
            result.append((node, readers, writers))
        return result

    # -- nodes -------------------------------------------------------------------------------

    def add_node(self, node: NodeInfo, key: object) -> None:
        self._nodes[key] = node
        self.graph.add_node(node, key)
        self.discovery.changed()

    def remove_node(self, node: NodeInfo, key: object) -> None:
        self._nodes.pop(key, None)
        self.graph.remove_node(node, key)
        if not self.closed:
            self.discovery.changed()

    # -- endpoints ---------------------------------------------------------------------------

    def create_publisher(self, spec: EndpointSpec) -> PublisherLink:
        from aiorobo.transport.dds._topics import DdsPublisher

        if spec.message is None or spec.message.definition is None:
            raise InterfaceError(f"a DDS publisher on {spec.info.name} needs a message type")
        return DdsPublisher(self, spec, spec.message)

    def create_subscription(self, spec: EndpointSpec, sink: Sink) -> SubscriptionLink:
        from aiorobo.transport.dds._topics import DdsSubscription

        if spec.message is None:  # raw: CDR bytes of the type its first publisher has
            codec = _codec_of(spec.info.type_name) if spec.info.type_name else None
            if codec is None:
                return _PendingRawSubscription(self, spec, sink)
            return DdsSubscription(self, spec, codec, sink, raw=True)
        if spec.message.definition is None:
            raise InterfaceError(f"a DDS subscription on {spec.info.name} needs a message type")
        return DdsSubscription(self, spec, spec.message, sink, raw=False)

    def create_service(self, spec: EndpointSpec, handler: RequestHandler) -> ServiceLink:
        from aiorobo.transport.dds._services import DdsServer

        return DdsServer(self, spec, handler)

    def create_client(self, spec: EndpointSpec) -> ClientLink:
        from aiorobo.transport.dds._services import DdsClient

        return DdsClient(self, spec)


def _codec_of(type_name: str) -> Codec | None:
    """A raw endpoint's codec for the shipped or registered type ``type_name`` (None if this
    process does not know it): DDS needs the type's definition to create a reader."""
    try:
        msg_type = _interface(type_name)
    except Exception:
        return None
    from aiorobo.codec import deserialize, serialize

    def decode(data: bytes) -> Any:
        return deserialize(data, msg_type)

    spec = getattr(msg_type, "__ros_spec__", None)
    if spec is None:
        return None
    return Codec(serialize, decode, spec, str(getattr(msg_type, "__ros_hash__", "") or ""))


def _owned(info: EndpointInfo, node: NodeInfo) -> bool:
    return info.node_name == node.name and info.node_namespace == node.namespace


def _range(value: str | None) -> str:
    return discovery_range(value)


def _peers(value: Sequence[str] | None) -> tuple[str, ...]:
    return static_peers(value)


class _PendingRawSubscription(SubscriptionLink):
    """A raw subscription of any type: DDS needs the type to create a reader, so it waits
    for the first publisher of the topic to appear in the graph and takes its type."""

    def __init__(self, transport: DdsTransport, spec: EndpointSpec, sink: Sink):
        self.transport = transport
        self.spec = spec
        self.sink = sink
        self.inner: SubscriptionLink | None = None
        self._stop = transport.graph.add_listener(self._on_graph)
        for endpoint in list(transport.graph.endpoints(EndpointKind.PUBLISHER, spec.info.name)):
            self._adopt(endpoint)

    def _on_graph(self, event: GraphEvent) -> None:
        endpoint = event.endpoint
        if (
            endpoint is not None
            and endpoint.kind is EndpointKind.PUBLISHER
            and endpoint.name == self.spec.info.name
        ):
            self._adopt(endpoint)

    def _adopt(self, endpoint: EndpointInfo) -> None:
        from aiorobo.transport.dds._topics import DdsSubscription

        if self.inner is not None or not endpoint.type_name:
            return
        codec = _codec_of(endpoint.type_name)
        if codec is None:
            return  # a type this process does not know: wait for another publisher
        self._stop()
        info = dataclasses.replace(self.spec.info, type_name=endpoint.type_name)
        spec = dataclasses.replace(self.spec, info=info)
        self.inner = DdsSubscription(self.transport, spec, codec, self.sink, raw=True)

    def matched_count(self) -> int:
        return 0 if self.inner is None else self.inner.matched_count()

    def close(self) -> None:
        self._stop()
        if self.inner is not None:
            self.inner.close()
