"""The ROS graph on DDS: DDS discovery plus ``ros_discovery_info``, as rmw_dds_common keeps it.

DDS tells which participants, writers and readers exist (the built-in topics, with each
endpoint's topic, type and QoS, and the type hash in its USER_DATA); each ROS participant
publishes a :class:`ParticipantEntitiesInfo` on ``ros_discovery_info`` saying which of its
readers and writers belong to which node. Joining the two gives the nodes and endpoints of
the graph. This participant publishes its own (transient local, so late joiners get it).
Everything here runs on the loop's thread; listeners only queue work through the caller.
"""

from __future__ import annotations

import dataclasses
import logging
from typing import TYPE_CHECKING, Any

from cyclonedds._clayer import ddspy_take, ddspy_write
from cyclonedds.builtin import (
    BuiltinDataReader,
    BuiltinTopicDcpsParticipant,
    BuiltinTopicDcpsPublication,
    BuiltinTopicDcpsSubscription,
)
from cyclonedds.core import InstanceState, Listener, Policy, Qos, SampleState, ViewState
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from aiorobo._msgs.rmw_dds_common.msg import Gid, NodeEntitiesInfo, ParticipantEntitiesInfo
from aiorobo.codec import deserialize, serialize
from aiorobo.transport._graph import EndpointInfo, EndpointKind, NodeInfo
from aiorobo.transport.dds._loop import on_dds_thread
from aiorobo.transport.dds._names import (
    DISCOVERY_TOPIC,
    TopicRole,
    format_user_data,
    parse_user_data,
    split_dds_topic,
)
from aiorobo.transport.dds._qos import from_dds_qos
from aiorobo.transport.dds._types import topic_type

if TYPE_CHECKING:
    from aiorobo.transport.dds._host import DdsHost

__all__ = ["Discovery", "RemoteEndpoint"]

_log = logging.getLogger("aiorobo.transport.dds")
_ANY = SampleState.Any | ViewState.Any | InstanceState.Any
_BATCH = 256
#: what rmw reports for an endpoint whose participant names no node for it
UNKNOWN_NODE = ("_NODE_NAMESPACE_UNKNOWN_", "_NODE_NAME_UNKNOWN_")


@dataclasses.dataclass(frozen=True, slots=True)
class RemoteEndpoint:
    """A writer or reader of another participant, as DDS discovery describes it."""

    gid: bytes
    participant: bytes
    topic: str
    type_name: str
    writer: bool
    qos: Any
    user_data: dict[str, str]


def _kind(role: str, writer: bool) -> EndpointKind | None:
    if role == TopicRole.TOPIC:
        return EndpointKind.PUBLISHER if writer else EndpointKind.SUBSCRIPTION
    if role == TopicRole.REQUEST:  # a server reads requests, a client writes them
        return EndpointKind.CLIENT if writer else EndpointKind.SERVICE
    return None  # the reply half of a service or client: not a graph entity of its own


class Discovery:
    """Keeps the transport's graph current from DDS; publishes this participant's nodes."""

    def __init__(self, transport: DdsHost) -> None:
        self.transport = transport
        self.own = transport.participant_gid
        self._endpoints: dict[bytes, RemoteEndpoint] = {}
        self._in_graph: dict[bytes, EndpointInfo] = {}
        self._enclaves: dict[bytes, str] = {}
        self._nodes: dict[bytes, list[tuple[str, str, set[bytes]]]] = {}
        self._publish_due = False
        dp = transport.participant
        caller = transport.caller

        def listener(take: Any) -> Listener:
            run = self._guarded(take)
            return Listener(on_data_available=on_dds_thread(lambda _reader: caller.call_soon(run)))  # type: ignore[no-untyped-call]

        self._participants = BuiltinDataReader(
            dp, BuiltinTopicDcpsParticipant, listener=listener(self._take_participants)
        )
        self._writers = BuiltinDataReader(
            dp, BuiltinTopicDcpsPublication, listener=listener(self._take_writers)
        )
        self._readers = BuiltinDataReader(
            dp, BuiltinTopicDcpsSubscription, listener=listener(self._take_readers)
        )
        info_type = topic_type(ParticipantEntitiesInfo)
        self._topic = Topic(dp, DISCOVERY_TOPIC, info_type)
        hash_data = format_user_data(typehash=ParticipantEntitiesInfo.__ros_hash__)
        common = [
            Policy.Reliability.Reliable(max_blocking_time=100_000_000),
            Policy.Durability.TransientLocal,
            Policy.Userdata(hash_data),
            Policy.WriterDataLifecycle(autodispose=False),
        ]
        self._info_writer = DataWriter(
            transport.dds_publisher,
            self._topic,
            Qos(*common, Policy.History.KeepLast(1),
                Policy.DurabilityService(0, Policy.History.KeepLast(1), -1, -1, -1)),
        )  # fmt: skip
        self._info_reader = DataReader(
            transport.dds_subscriber,
            self._topic,
            Qos(*common, Policy.History.KeepAll, Policy.IgnoreLocal.Participant),
            listener=listener(self._take_info),
        )
        caller.call_soon(self._guarded(self._take_all))

    # -- reading ----------------------------------------------------------------------------

    def _guarded(self, take: Any) -> Any:
        def run() -> None:
            if not self.transport.closed:
                take()

        return run

    def _take_all(self) -> None:
        self._take_participants()
        self._take_writers()
        self._take_readers()
        self._take_info()

    def _take_participants(self) -> None:
        for sample in self._participants.take(_BATCH):
            gid = sample.key.bytes
            if gid == self.own:
                continue
            if sample.sample_info.instance_state != InstanceState.Alive:
                self._participant_gone(gid)
                continue
            user_data = parse_user_data(_user_data(getattr(sample, "qos", None)))
            self._enclaves[gid] = user_data.get("enclave", "/")

    def _participant_gone(self, gid: bytes) -> None:
        self._enclaves.pop(gid, None)
        self._set_nodes(gid, [])
        for egid in [e.gid for e in self._endpoints.values() if e.participant == gid]:
            self._endpoint_gone(egid)

    def _take_writers(self) -> None:
        self._take_endpoints(self._writers, writer=True)

    def _take_readers(self) -> None:
        self._take_endpoints(self._readers, writer=False)

    def _take_endpoints(self, reader: BuiltinDataReader, *, writer: bool) -> None:
        while True:
            samples = reader.take(_BATCH)
            for sample in samples:
                self._on_endpoint(sample, writer)
            if len(samples) < _BATCH:
                return

    def _on_endpoint(self, sample: Any, writer: bool) -> None:
        gid = sample.key.bytes
        if sample.sample_info.instance_state != InstanceState.Alive:
            self._endpoint_gone(gid)
            return
        participant = sample.participant_key.bytes
        if participant == self.own or sample.topic_name == DISCOVERY_TOPIC:
            return
        endpoint = RemoteEndpoint(
            gid, participant, sample.topic_name, sample.type_name, writer, sample.qos,
            parse_user_data(_user_data(sample.qos)),
        )  # fmt: skip
        self._endpoints[gid] = endpoint
        self._update(endpoint)

    def _endpoint_gone(self, gid: bytes) -> None:
        self._endpoints.pop(gid, None)
        info = self._in_graph.pop(gid, None)
        if info is not None:
            self.transport.graph.remove_endpoint(gid)

    def _take_info(self) -> None:
        while True:
            taken = ddspy_take(self._info_reader._ref, _ANY, _BATCH)
            if isinstance(taken, int) or not taken:
                return
            for data, info in taken:
                if not info.valid_data:
                    continue
                try:
                    msg = deserialize(data, ParticipantEntitiesInfo)
                except Exception as exc:
                    _log.warning("ignoring a malformed ros_discovery_info sample: %s", exc)
                    continue
                gid = bytes(msg.gid.data)
                if gid == self.own:
                    continue
                nodes = [
                    (
                        node.node_namespace,
                        node.node_name,
                        {bytes(g.data) for g in (*node.reader_gid_seq, *node.writer_gid_seq)},
                    )
                    for node in msg.node_entities_info_seq
                ]
                self._set_nodes(gid, nodes)
            if len(taken) < _BATCH:
                return

    def _set_nodes(self, participant: bytes, nodes: list[tuple[str, str, set[bytes]]]) -> None:
        graph = self.transport.graph
        old = self._nodes.pop(participant, [])
        enclave = self._enclaves.get(participant, "/")
        new_keys = {(ns, name) for ns, name, _ in nodes}
        for ns, name, _ in old:
            if (ns, name) not in new_keys:
                graph.remove_node(NodeInfo(name, ns, enclave, local=False), (participant, ns, name))
        if nodes:
            self._nodes[participant] = nodes
        for ns, name, _ in nodes:
            graph.add_node(NodeInfo(name, ns, enclave, local=False), (participant, ns, name))
        for endpoint in list(self._endpoints.values()):
            if endpoint.participant == participant:
                self._update(endpoint)

    def _node_of(self, endpoint: RemoteEndpoint) -> tuple[str, str]:
        for ns, name, gids in self._nodes.get(endpoint.participant, ()):
            if endpoint.gid in gids:
                return ns, name
        return UNKNOWN_NODE

    def _update(self, endpoint: RemoteEndpoint) -> None:
        """Put ``endpoint`` in the graph as it now stands (or take it out)."""
        split = split_dds_topic(endpoint.topic, endpoint.type_name)
        kind = None if split is None else _kind(split[0], endpoint.writer)
        if split is None or kind is None:
            return
        _, name, ros_type = split
        namespace, node = self._node_of(endpoint)
        type_hash = endpoint.user_data.get("typehash", "")
        info = EndpointInfo(
            kind=kind,
            name=name,
            type_name=ros_type,
            type_hash=type_hash if type_hash.startswith("RIHS01_") else "",
            qos=from_dds_qos(endpoint.qos),
            node_name=node,
            node_namespace=namespace,
            gid=endpoint.gid,
        )
        known = self._in_graph.get(endpoint.gid)
        if known == info:
            return
        graph = self.transport.graph
        if known is not None:
            graph.remove_endpoint(endpoint.gid)
        self._in_graph[endpoint.gid] = info
        graph.add_endpoint(info)

    def remote(self, gid: bytes) -> RemoteEndpoint | None:
        """What discovery knows of the remote endpoint ``gid``."""
        return self._endpoints.get(gid)

    # -- publishing -------------------------------------------------------------------------

    def changed(self) -> None:
        """This participant's nodes or endpoints changed: publish them (once per loop turn)."""
        if not self._publish_due:
            self._publish_due = True
            self.transport.caller.call_soon(self.publish)

    def publish(self) -> None:
        """Publish this participant's nodes and their endpoints on ``ros_discovery_info``."""
        self._publish_due = False
        transport = self.transport
        if transport.closed:
            return
        nodes = []
        for node, readers, writers in transport.local_nodes():
            nodes.append(
                NodeEntitiesInfo(
                    node_namespace=node.namespace,
                    node_name=node.name,
                    reader_gid_seq=[Gid(data=g) for g in readers],
                    writer_gid_seq=[Gid(data=g) for g in writers],
                )
            )
        msg = ParticipantEntitiesInfo(gid=Gid(data=self.own), node_entities_info_seq=nodes)
        ddspy_write(self._info_writer._ref, serialize(msg))


def _user_data(qos: Any) -> bytes:
    if qos is None:
        return b""
    try:
        policy = qos[Policy.Userdata]
    except Exception:
        return b""
    return bytes(getattr(policy, "data", b"") or b"")
