"""What endpoints report: the graph records they name and the events they receive.

Pure, frozen dataclasses with no behaviour, imported by the transports (which create them) and
by the runtime (which hands them to users through ``endpoint.events()``). Everything here is
re-exported from :mod:`aiorobo`.

Records:

- :class:`EndpointKind`, :class:`NodeInfo`, :class:`EndpointInfo`: a node or an endpoint of
  the graph;
- :class:`MessageInfo`: what a subscription knows about one received message.

Events (the union :data:`EndpointEvent`):

- :class:`Matched`: the number of matched remote endpoints changed;
- :class:`IncompatibleQoS`: a transport that enforces QoS compatibility (DDS) refused a peer;
- :class:`IncompatibleType`: a peer on the same name carries another type, or the same type
  name with another definition (type hash); they do not connect;
- :class:`LivelinessChanged`, :class:`LivelinessLost`, :class:`DeadlineMissed`: ROS 2's
  liveliness and deadline statuses;
- :class:`RemoteLiveliness`: a transport's notice that a matched MANUAL_BY_TOPIC publisher lost
  or regained its liveliness (subscriptions turn it into :class:`LivelinessChanged`; it never
  reaches users).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from aiorobo.qos import Policy, QoS

__all__ = (
    "DeadlineMissed",
    "EndpointEvent",
    "EndpointInfo",
    "EndpointKind",
    "IncompatibleQoS",
    "IncompatibleType",
    "LivelinessChanged",
    "LivelinessLost",
    "Matched",
    "MessageInfo",
    "NodeInfo",
    "RemoteLiveliness",
)


class EndpointKind(enum.Enum):
    """What an endpoint is."""

    PUBLISHER = "publisher"
    SUBSCRIPTION = "subscription"
    SERVICE = "service"
    CLIENT = "client"


@dataclass(frozen=True, slots=True)
class NodeInfo:
    """A node in the graph."""

    name: str
    namespace: str
    enclave: str = "/"
    local: bool = field(default=True, compare=False)

    @property
    def fqn(self) -> str:
        """The fully qualified name (``/robot1/talker``)."""
        return f"{self.namespace.rstrip('/')}/{self.name}"


@dataclass(frozen=True, slots=True)
class EndpointInfo:
    """A publisher, subscription, service server or client, with its type and QoS.

    ``name`` is the fully qualified topic or service name; ``type_hash`` is the RIHS01 hash of
    the type's definition ('' when unknown); ``gid`` is 16 bytes, unique in the graph.
    """

    kind: EndpointKind
    name: str
    type_name: str
    type_hash: str
    qos: QoS
    node_name: str
    node_namespace: str
    gid: bytes

    @property
    def node_fqn(self) -> str:
        """The fully qualified name of the node that owns the endpoint."""
        return f"{self.node_namespace.rstrip('/')}/{self.node_name}"


@dataclass(frozen=True, slots=True)
class MessageInfo:
    """What a subscription knows about one received message (``sub.with_info()``)."""

    source_timestamp: int  #: ns since the epoch, on the publisher's clock
    received_timestamp: int  #: ns since the epoch, on the subscriber's clock
    publisher_gid: bytes  #: 16 bytes
    sequence_number: int  #: per publisher, from 1


@dataclass(frozen=True, slots=True)
class IncompatibleQoS:
    """A transport that enforces QoS compatibility refused a matching endpoint (both sides get
    this). Only DDS-style transports refuse; memory and Zenoh match every QoS."""

    policy: Policy
    reason: str
    remote: EndpointInfo
    total_count: int


@dataclass(frozen=True, slots=True)
class IncompatibleType:
    """An endpoint on the same name carries another type, or the same type name with another
    definition (``reason`` says which); they do not connect. Reported once per such peer."""

    remote: EndpointInfo
    total_count: int
    reason: str = ""


@dataclass(frozen=True, slots=True)
class Matched:
    """The number of matched remote endpoints changed."""

    current_count: int
    change: int
    remote: EndpointInfo


@dataclass(frozen=True, slots=True)
class LivelinessChanged:
    """A subscription's count of live publishers changed (ROS 2's liveliness-changed status)."""

    alive_count: int
    not_alive_count: int
    alive_count_change: int
    not_alive_count_change: int


@dataclass(frozen=True, slots=True)
class RemoteLiveliness:
    """A matched MANUAL_BY_TOPIC publisher lost (``alive=False``) or regained its liveliness.

    Transports deliver it to the publisher's matched subscriptions, which turn it into
    :class:`LivelinessChanged`.
    """

    remote: EndpointInfo
    alive: bool


@dataclass(frozen=True, slots=True)
class DeadlineMissed:
    """A deadline passed without a message (subscription) or a publish (publisher)."""

    total_count: int
    total_count_change: int


@dataclass(frozen=True, slots=True)
class LivelinessLost:
    """A MANUAL_BY_TOPIC publisher did not assert its liveliness within its lease."""

    total_count: int
    total_count_change: int


#: Every event an endpoint's ``on_event`` receives.
EndpointEvent = (
    IncompatibleQoS
    | IncompatibleType
    | Matched
    | LivelinessChanged
    | DeadlineMissed
    | LivelinessLost
    | RemoteLiveliness
)
