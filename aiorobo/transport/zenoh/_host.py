"""What the Zenoh endpoints (:mod:`._topics`, :mod:`._services`) use of their transport.

A protocol, so that the endpoint modules do not import :mod:`._transport` (which creates
them): the import graph stays a tree, type-only imports included. ``ZenohTransport``
satisfies it.
"""

from __future__ import annotations

from typing import Any, Protocol

import zenoh

from aiorobo.transport import LocalEndpoint
from aiorobo.transport._graph import GraphCache
from aiorobo.transport.zenoh._bridge import LoopCaller
from aiorobo.transport.zenoh._sender import PutSender

__all__ = ["EndpointHost"]


class EndpointHost(Protocol):
    """The session, the graph and the bookkeeping of local endpoints."""

    @property
    def session(self) -> zenoh.Session:
        """The open Zenoh session."""
        ...

    @property
    def graph(self) -> GraphCache:
        """The graph as this session sees it."""
        ...

    @property
    def caller(self) -> LoopCaller:
        """Hands work from Zenoh's threads to the loop."""
        ...

    @property
    def keep_all_wait(self) -> float:
        """Seconds a full KEEP_ALL subscription holds Zenoh back."""
        ...

    @property
    def busy_poll(self) -> float:
        """Seconds a subscription's loop keeps polling after a sample."""
        ...

    def add_sender(self, sender: PutSender) -> PutSender:
        """Remember a KEEP_ALL publisher's sender, so that closing flushes it."""
        ...

    def withdraw(self, local: LocalEndpoint) -> bool:
        """Remove a local endpoint from the graph; False if it was withdrawn already."""
        ...

    def local_endpoint(self, gid: bytes) -> LocalEndpoint | None:
        """This session's endpoint with wire GID ``gid``, if it is one."""
        ...

    def sent_sequences(self) -> dict[bytes, int]:
        """The last sequence number each of this session's publishers has sent, by GID."""
        ...

    def undeclare(self, entity: Any) -> None:
        """Undeclare a Zenoh entity, ignoring a session closed meanwhile."""
        ...
