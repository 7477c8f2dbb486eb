"""The transport contract: what topics, services and the graph need from a transport.

A transport moves **data** between endpoints. It never sees the runtime's classes: endpoints
describe themselves with an :class:`EndpointSpec` (graph identity, QoS, type name and hash,
how to encode and decode payloads, service options, an event callback), and deliver into, or
receive from, small protocols. To write one, subclass :class:`Transport` and pass it to
``aiorobo.Context(transport=MyTransport())``; run the conformance suite against it.

Shipped transports (loaded lazily by name, independent of each other):

- ``memory`` (:mod:`aiorobo.transport.memory`): one process; sealed message objects travel by
  reference (zero copy); ``memory+cdr`` round-trips every payload through the codec;
- ``zenoh`` (:mod:`aiorobo.transport.zenoh`): rmw_zenoh's wire format;
- ``dds`` (:mod:`aiorobo.transport.dds`): ROS 2's DDS mapping, as rmw_cyclonedds speaks it.

Topics
------
A publisher hands its link one :data:`Sample` per message,
``(payload, source_timestamp_ns, sequence_number, origin)``: the (sealed) message object, its
source timestamp on the publisher's clock, the publisher's sequence number (from 1) and the
publisher's :class:`Origin`. :meth:`PublisherLink.send_nowait` delivers or raises
:class:`~aiorobo.WouldBlock` (nothing delivered) when a KEEP_ALL peer is full;
:meth:`PublisherLink.send` waits for room; :attr:`PublisherLink.blocking` says whether the
wait can happen at all. A link whose samples go unchanged to exactly one in-process sink sets
:attr:`PublisherLink.direct` to it (and calls ``on_direct_change`` when that changes): the
publisher then offers to that sink itself, the zero-copy path.

A subscription gives its transport a :class:`Sink` and the transport delivers samples into it
(on the event loop's thread): ``sink.offer(sample)`` adds one (False only when a KEEP_ALL sink
is full: then wait, look at ``sink.room()`` again, or count the sample as lost),
``sink.count_lost(n)`` counts samples lost before the sink (network gaps, malformed data), and
``sink.closed`` says that delivery is over. For typed subscriptions the payload is the decoded
message (``spec.message.decode(cdr)``); for raw ones (``spec.message is None``) it is the CDR
bytes, serialized with the publisher's codec.

Services
--------
A server's link calls a :data:`RequestHandler` with one :class:`IncomingRequest` per request;
the server answers it exactly once (``reply``, ``reply_error``, ``reject``). A client's link
sends one request per :meth:`ClientLink.request`, matched to its reply by sequence number.
Payloads are message objects; ``spec.request`` / ``spec.response`` encode and decode them where
they cross as bytes; ``spec.reply_timeout`` says how long a client waits for a reply
(``math.inf`` for an action's ``get_result``).

Matching and events
-------------------
A transport decides which endpoints are matched and tells each endpoint through
``spec.on_event`` (:mod:`aiorobo.events`): :class:`~aiorobo.events.Matched`,
:class:`~aiorobo.events.IncompatibleType` (another type, or the same type name with another
hash), :class:`~aiorobo.events.IncompatibleQoS` (only where the transport really refuses),
:class:`~aiorobo.events.RemoteLiveliness`. QoS compatibility is a property of the transport, as
in ROS 2: :mod:`aiorobo.transport._matching` writes matching once, with the rule sets
:data:`RMW_ZENOH_RULES` (every publisher matches every subscription of the same type and hash;
memory and Zenoh) and :data:`DDS_RULES` (DDS's request-offered rules); a transport picks one
in :attr:`Transport.rules` and uses a :class:`Matcher`.

Threads
-------
Every call into a link and every call a transport makes into a sink, a request handler or an
``on_event`` happens on the event loop's thread. Transports that receive on other threads hand
data to the loop themselves (in batches: one wake-up per batch, not per sample).
"""

from __future__ import annotations

import abc
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import anyio

from aiorobo._errors import ServiceTimeout, WouldBlock
from aiorobo.events import EndpointEvent, EndpointInfo, NodeInfo
from aiorobo.transport._graph import GraphCache
from aiorobo.transport._matching import (
    DDS_RULES,
    RMW_ZENOH_RULES,
    LocalEndpoint,
    Matcher,
    MatchRules,
)

__all__ = (
    "DDS_RULES",
    "RMW_ZENOH_RULES",
    "ClientLink",
    "Codec",
    "EndpointSpec",
    "IncomingRequest",
    "LocalEndpoint",
    "MatchRules",
    "Matcher",
    "Origin",
    "PublisherLink",
    "RequestContext",
    "RequestHandler",
    "Sample",
    "ServiceLink",
    "Sink",
    "SubscriptionLink",
    "Transport",
    "new_gid",
)


# -- data ---------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Origin:
    """The publisher side of a sample: its GID, and its lifespan in ns (0: infinite)."""

    gid: bytes
    lifespan_ns: int = 0


#: What a publisher sends and a sink receives: (payload, source timestamp ns, sequence number,
#: origin). The payload is a message object, or CDR bytes for raw subscriptions.
Sample = tuple[Any, int, int, Origin]


@dataclass(frozen=True, slots=True)
class Codec:
    """How the values of one type become CDR bytes and back (built by the runtime).

    ``encode`` raises the codec's EncodeError on a value it cannot write; ``decode`` raises
    :class:`~aiorobo.DecodeError` on bytes it cannot read.
    """

    encode: Callable[[Any], bytes]
    decode: Callable[[bytes], Any]
    #: the type's parsed definition (an :mod:`aiorobo.idl` message spec: its name and wire
    #: fields), for transports that declare types to their middleware (DDS); None if unknown
    definition: Any = None
    #: the type's own RIHS01 hash ('' if unknown)
    type_hash: str = ""


@dataclass(frozen=True, slots=True)
class EndpointSpec:
    """What a transport needs to create an endpoint.

    - ``info``: graph identity, kind, name, type name and RIHS01 hash ('' for a raw endpoint of
      any type), QoS;
    - ``on_event``: receives :data:`~aiorobo.events.EndpointEvent` values, on the loop's
      thread;
    - ``message``: a topic's payload codec; None for a raw subscription (its payloads are CDR
      bytes);
    - ``request`` / ``response``: a service's codecs (servers decode requests and encode
      responses, clients the other way round);
    - ``reply_timeout``: how long (s) a client waits for a reply: None for the transport's
      default, ``math.inf`` for as long as it takes (an action's ``get_result``).
    """

    info: EndpointInfo
    on_event: Callable[[EndpointEvent], None]
    message: Codec | None = None
    request: Codec | None = None
    response: Codec | None = None
    reply_timeout: float | None = None


@runtime_checkable
class Sink(Protocol):
    """Where a transport delivers one subscription's samples (the runtime's bounded queue).

    All methods are called on the event loop's thread.
    """

    @property
    def closed(self) -> bool:
        """True once the subscription stopped receiving (offers are discarded)."""
        ...

    def offer(self, item: Any) -> bool:
        """Add ``item`` without waiting. KEEP_LAST always accepts (dropping its oldest item,
        counted); KEEP_ALL returns False, adding nothing, when full."""
        ...

    def room(self) -> int:
        """How many items :meth:`offer` accepts now without dropping or refusing one."""
        ...

    def count_lost(self, n: int = 1) -> None:
        """Count ``n`` samples lost before reaching the sink (in the subscription's
        ``statistics().dropped``)."""
        ...

    async def put(self, item: Any) -> None:
        """Add ``item``, waiting for room under KEEP_ALL (in-process backpressure)."""
        ...


@dataclass(frozen=True, slots=True)
class RequestContext:
    """Where a request comes from: the client's GID, its sequence number and send time (ns)."""

    client_gid: bytes
    sequence_number: int
    source_timestamp: int


# -- links: a transport's side of an endpoint ---------------------------------------------------


class PublisherLink(abc.ABC):
    """A transport's publisher: delivers samples to every matched subscription.

    ``blocking`` is True while publishing may have to wait (a matched KEEP_ALL subscription,
    or a publisher that applies backpressure itself), so that publishing must try
    :meth:`try_send` and fall back on :meth:`send`; otherwise :meth:`send_nowait` never fails.
    ``direct`` is the one sink samples go to unchanged (an in-process link's only peer), else
    None; the link calls ``on_direct_change`` (if set) whenever it changes.
    """

    blocking: bool = False
    direct: Sink | None = None
    on_direct_change: Callable[[], None] | None = None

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
        liveliness (a :class:`~aiorobo.events.RemoteLiveliness` event for each)."""

    def set_direct(self, sink: Sink | None) -> None:
        """For implementations: change :attr:`direct` and tell the publisher."""
        self.direct = sink
        if self.on_direct_change is not None:
            self.on_direct_change()

    @abc.abstractmethod
    def close(self) -> None:
        """Withdraw the publisher from the graph."""


class SubscriptionLink(abc.ABC):
    """A transport's subscription: fills its sink with samples until closed."""

    @abc.abstractmethod
    def matched_count(self) -> int:
        """How many publishers are matched."""

    @abc.abstractmethod
    def close(self) -> None:
        """Stop delivery and withdraw the subscription from the graph (the sink stays the
        runtime's to close)."""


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

    async def request_within(self, payload: Any, sequence_number: int, timeout: float) -> Any:
        """:meth:`request` with a time limit: raises ServiceTimeout (and withdraws the
        request) when no reply came within ``timeout`` seconds.

        A link that waits for its reply in its own way (polling) overrides this to check the
        deadline where it waits, instead of around the call.
        """
        with anyio.move_on_after(timeout):
            return await self.request(payload, sequence_number)
        raise ServiceTimeout(f"no reply within {timeout} s")

    @abc.abstractmethod
    def pending_count(self) -> int:
        """Requests sent and not answered yet."""

    @abc.abstractmethod
    def close(self) -> None:
        """Withdraw the client (pending requests fail with ClosedError)."""


# -- the transport ------------------------------------------------------------------------------


class Transport(abc.ABC):
    """A way for nodes to reach each other. One per context; started and closed by it.

    ``graph`` is the transport's :class:`~aiorobo.transport._graph.GraphCache`, which it keeps
    current (every endpoint it creates, and every remote one it discovers); ``aiorobo.graph``
    reads it. ``rules`` says which endpoints match (:data:`RMW_ZENOH_RULES` or
    :data:`DDS_RULES`).
    """

    #: The name users select it by (``Context(transport="memory")``).
    name: ClassVar[str]
    #: True when payloads cross as CDR bytes (so every message is serialized).
    serializes: ClassVar[bool] = False
    #: Which endpoints match: QoS compatibility is a property of the transport.
    rules: ClassVar[MatchRules] = RMW_ZENOH_RULES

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
    def create_subscription(self, spec: EndpointSpec, sink: Sink) -> SubscriptionLink:
        """Create a subscription delivering into ``sink`` (CDR bytes when ``spec.message`` is
        None)."""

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
