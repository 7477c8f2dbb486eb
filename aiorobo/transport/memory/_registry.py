"""What the memory transport's links need from the transport (a protocol, so that the links'
modules do not import the transport's)."""

from __future__ import annotations

from typing import Protocol

from aiorobo.transport import LocalEndpoint

__all__ = ["Registry"]


class Registry(Protocol):
    """The memory transport as its endpoints see it."""

    #: True in ``memory+cdr`` mode: payloads are round-tripped through the codec
    cdr: bool

    def local(self, gid: bytes) -> LocalEndpoint | None:
        """The endpoint with this GID, if it is still there."""
        ...

    def withdraw(self, endpoint: LocalEndpoint) -> bool:
        """Take ``endpoint`` out of the graph; False if it was withdrawn already."""
        ...
