"""The transport interface: what topics, services, actions and the graph need from a transport.

Two kinds of transport implement it:

- in process (:mod:`aiorobo.transport.memory`): message objects travel by reference (sealed,
  so zero-copy is safe); ``memory+cdr`` round-trips each message through the codec;
- over a network (:mod:`aiorobo.transport.zenoh`): CDR bytes plus sample info (publisher GID,
  sequence number, source timestamp).

Delivery into a subscription always goes through its :class:`~aiorobo._channel.Channel` as a
:data:`Sample` tuple ``(payload, source_timestamp_ns, sequence_number, origin)``, where
``payload`` is a message object (typed subscriptions) or ``bytes`` (raw subscriptions) and
``origin`` describes the publisher (:class:`Origin`).
"""

from __future__ import annotations

import abc
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

from aiorobo._channel import Channel
from aiorobo._errors import WouldBlock
from aiorobo.qos import Policy
from aiorobo.transport._graph import EndpointInfo, GraphCache, NodeInfo

__all__ = [
    "ClientLink",
    "EndpointEvent",
    "EndpointSpec",
    "IncomingRequest",
    "IncompatibleQoS",
    "IncompatibleType",
    "LivelinessChanged",
    "Matched",
    "MessageInfo",
    "Origin",
    "PublisherLink",
    "RemoteLiveliness",
    "RequestContext",
    "RequestHandler",
    "Sample",
    "ServiceLink",
    "SubscriptionLink",
    "Transport",
    "new_gid",
]


@dataclass(frozen=True, slots=True)
class Origin:
    """The publisher side of a sample: its GID, and its lifespan in ns (0: infinite)."""

    gid: bytes
    lifespan_ns: int = 0


#: What a channel carries: (payload, source timestamp ns, sequence number, origin)
Sample = tuple[Any, int, int, Origin]


@dataclass(frozen=True, slots=True)
class MessageInfo:
    """What a subscription knows about one received message (``sub.with_info()``)."""

    source_timestamp: int  #: ns since the epoch, on the publisher's clock
    received_timestamp: int  #: ns since the epoch, on the subscriber's clock
    publisher_gid: bytes  #: 16 bytes
    sequence_number: int  #: per publisher, from 1


# -- events an endpoint receives ---------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class IncompatibleQoS:
    """A matching endpoint was refused because of a QoS policy (both sides get this)."""

    policy: Policy
    reason: str
    remote: EndpointInfo
    total_count: int


@dataclass(frozen=True, slots=True)
class IncompatibleType:
    """An endpoint on the same name carries another type; they do not connect."""

    remote: EndpointInfo
    total_count: int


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


EndpointEvent = (
    IncompatibleQoS
    | IncompatibleType
    | Matched
    | LivelinessChanged
    | DeadlineMissed
    | LivelinessLost
    | RemoteLiveliness
)


@dataclass(frozen=True, slots=True)
class EndpointSpec:
    """What a transport needs to create an endpoint.

    ``msg_type`` is the Python class (a Message subclass, a Service or an Action), or ``None``
    for a raw endpoint of any type. ``on_event`` receives :data:`EndpointEvent` values, on the
    event loop's thread.
    """

    info: EndpointInfo
    msg_type: Any
    on_event: Callable[[EndpointEvent], None]


# -- links: a transport's side of an endpoint ---------------------------------------------------


class PublisherLink(abc.ABC):
    """A transport's publisher: delivers samples to every matched subscription.

    ``blocking`` is True while some matched subscription applies backpressure (KEEP_ALL), so
    that publishing must go through :meth:`send`; otherwise :meth:`send_nowait` never fails.
    """

    blocking: bool = False

    @abc.abstractmethod
    def send_nowait(self, sample: Sample) -> None:
        """Deliver without waiting; raise WouldBlock (delivering nothing) if a KEEP_ALL peer is
        full."""

    @abc.abstractmethod
    async def send(self, sample: Sample) -> None:
        """Deliver, waiting for room in KEEP_ALL subscriptions (backpressure)."""

    def try_send(self, sample: Sample) -> bool:
        """Deliver if that needs no waiting and return True; else deliver nothing, return False."""
        try:
            self.send_nowait(sample)
        except WouldBlock:
            return False
        return True

    @abc.abstractmethod
    def matched_count(self) -> int:
        """How many subscriptions are matched."""

    def set_alive(self, alive: bool) -> None:  # noqa: B027 - optional
        """Tell matched subscriptions that a MANUAL_BY_TOPIC publisher lost or regained its
        liveliness (a :class:`RemoteLiveliness` event for each)."""

    @abc.abstractmethod
    def close(self) -> None:
        """Withdraw the publisher from the graph."""


class SubscriptionLink(abc.ABC):
    """A transport's subscription: fills a channel with samples."""

    @abc.abstractmethod
    def matched_count(self) -> int:
        """How many publishers are matched."""

    @abc.abstractmethod
    def close(self) -> None:
        """Stop delivery and withdraw the subscription from the graph."""


@dataclass(frozen=True, slots=True)
class RequestContext:
    """Where a request comes from: the client's GID, its sequence number and send time (ns)."""

    client_gid: bytes
    sequence_number: int
    source_timestamp: int


class IncomingRequest(abc.ABC):
    """One request as a server receives it; the server answers it exactly once.

    The transport sets :attr:`withdrawn` and calls :attr:`on_withdrawn` (which the server may
    set) when the client gives up (its call was cancelled or timed out, or it closed); answers
    after that are ignored.
    """

    payload: Any
    context: RequestContext
    withdrawn: bool = False
    on_withdrawn: Callable[[], None] | None = None

    @abc.abstractmethod
    def reply(self, payload: Any) -> None:
        """Send the response (the client's call returns it)."""

    @abc.abstractmethod
    def reply_error(self, error_type: str, message: str) -> None:
        """Tell the client the handler raised (its call raises ServiceError)."""

    @abc.abstractmethod
    def reject(self, reason: str) -> None:
        """Refuse the request unserved, e.g. when busy (the call raises ServiceUnavailable)."""


#: A server's request sink, called on the event loop's thread for each request; it must not
#: block or raise, and answers later through the request object.
RequestHandler = Callable[[IncomingRequest], None]


class ServiceLink(abc.ABC):
    """A transport's service server."""

    @abc.abstractmethod
    def close(self) -> None:
        """Withdraw the server; requests not answered yet fail with ServiceUnavailable."""


class ClientLink(abc.ABC):
    """A transport's service client. ``spec.on_event`` receives Matched events as servers
    come and go."""

    @abc.abstractmethod
    def server_count(self) -> int:
        """How many servers are available."""

    @abc.abstractmethod
    async def request(self, payload: Any, sequence_number: int) -> Any:
        """Send one request and wait for its reply.

        Raises ServiceUnavailable (no server, the server went away or refused the request),
        ServiceError (the handler raised). Cancelling the call withdraws the request.
        """

    @abc.abstractmethod
    def pending_count(self) -> int:
        """Requests sent and not answered yet."""

    @abc.abstractmethod
    def close(self) -> None:
        """Withdraw the client (pending requests fail with ClosedError)."""


# -- the transport ------------------------------------------------------------------------------


class Transport(abc.ABC):
    """A way for nodes to reach each other. One per context; started and closed by it."""

    #: The name users select it by (``Context(transport="memory")``).
    name: ClassVar[str]
    #: True when payloads cross as CDR bytes (so every message is serialized).
    serializes: ClassVar[bool] = False

    def __init__(self) -> None:
        self.graph = GraphCache()

    async def start(self) -> None:  # noqa: B027 - optional hook
        """Open sessions and connections (called once, by the context)."""

    async def aclose(self) -> None:  # noqa: B027 - optional hook
        """Release everything (called once, by the context)."""

    @abc.abstractmethod
    def add_node(self, node: NodeInfo, key: object) -> None:
        """Announce a node."""

    @abc.abstractmethod
    def remove_node(self, node: NodeInfo, key: object) -> None:
        """Withdraw a node."""

    @abc.abstractmethod
    def create_publisher(self, spec: EndpointSpec) -> PublisherLink:
        """Create a publisher and match it with existing subscriptions."""

    @abc.abstractmethod
    def create_subscription(
        self, spec: EndpointSpec, channel: Channel[Sample], *, raw: bool = False
    ) -> SubscriptionLink:
        """Create a subscription filling ``channel`` (with bytes payloads when ``raw``)."""

    def create_service(self, spec: EndpointSpec, handler: RequestHandler) -> ServiceLink:
        """Create a service server; ``handler`` receives every :class:`IncomingRequest`."""
        raise NotImplementedError(f"the {self.name} transport has no services yet")

    def create_client(self, spec: EndpointSpec) -> ClientLink:
        """Create a service client."""
        raise NotImplementedError(f"the {self.name} transport has no services yet")


_gid_lock = threading.Lock()
_gid_counter = 0
_gid_prefix = os.urandom(8)


def new_gid() -> bytes:
    """A 16-byte identifier unique in this process (random prefix, counter suffix)."""
    global _gid_counter
    with _gid_lock:
        _gid_counter += 1
        return _gid_prefix + _gid_counter.to_bytes(8, "big")
