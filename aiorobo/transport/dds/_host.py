"""What the DDS endpoints and discovery (:mod:`._topics`, :mod:`._services`,
:mod:`._discovery`, :mod:`._entities`) use of their transport.

A protocol, so that those modules do not import :mod:`._transport` (which creates them): the
import graph stays a tree, type-only imports included. ``DdsTransport`` satisfies it.
"""

from __future__ import annotations

from typing import Any, Protocol

from cyclonedds.pub import Publisher
from cyclonedds.sub import Subscriber
from cyclonedds.topic import Topic

from aiorobo.transport import Codec, EndpointSpec
from aiorobo.transport._graph import EndpointInfo, GraphCache, NodeInfo
from aiorobo.transport.dds._loop import LoopCaller

__all__ = ["DdsHost"]


class DdsHost(Protocol):
    """The participant, its DDS publisher and subscriber, the graph and the local
    endpoints' bookkeeping."""

    @property
    def closed(self) -> bool:
        """True once the transport is closing."""
        ...

    @property
    def graph(self) -> GraphCache:
        """The graph as this participant sees it."""
        ...

    @property
    def busy_poll(self) -> float:
        """Seconds a subscription keeps polling after a sample (0: it waits for a wake-up)."""
        ...

    @property
    def caller(self) -> LoopCaller:
        """Hands work from Cyclone's threads to the loop."""
        ...

    @property
    def errors(self) -> Any:
        """The channel that carries service error replies."""
        ...

    @property
    def participant(self) -> Any:
        """The open DDS participant."""
        ...

    @property
    def participant_gid(self) -> bytes:
        """The participant's GUID."""
        ...

    @property
    def dds_publisher(self) -> Publisher:
        """The one DDS publisher of the participant's writers."""
        ...

    @property
    def dds_subscriber(self) -> Subscriber:
        """The one DDS subscriber of the participant's readers."""
        ...

    def topic(self, name: str, definition: Any, *, header: bool = False) -> Topic[Any]:
        """The DDS topic ``name`` of ``msg_type`` (created once per participant)."""
        ...

    def type_hash(self, info: EndpointInfo, codec: Codec) -> str:
        """The RIHS01 hash an endpoint announces in USER_DATA."""
        ...

    def register(self, link: Any, spec: EndpointSpec, gid: bytes, *, writer: bool) -> EndpointInfo:
        """Put a local endpoint with DDS GUID ``gid`` in the graph (and announce it)."""
        ...

    def register_half(self, gid: bytes, info: EndpointInfo, *, writer: bool) -> None:
        """Announce the second DDS entity of a service or client (not a graph entity)."""
        ...

    def withdraw(self, gid: bytes) -> bool:
        """Take a local endpoint out of the graph; False if it was withdrawn already."""
        ...

    def local_nodes(self) -> list[tuple[NodeInfo, list[bytes], list[bytes]]]:
        """This participant's nodes with the GIDs of their readers and writers."""
        ...
