"""What the fault layer's links, views and plane ask of each other (so that none of their
modules imports another that imports it back)."""

from __future__ import annotations

from typing import Any, Protocol

from aiorobo.testing._flight_recorder import FlightRecorder
from aiorobo.transport._base import Sample, Transport

__all__ = ["PlaneProtocol", "ViewProtocol"]


class PlaneProtocol(Protocol):
    """The fault plane, as its views and links see it."""

    inner: Transport
    idle: bool
    recorder: FlightRecorder | None

    @property
    def recording(self) -> bool: ...

    def crashed(self, fqn: str) -> bool: ...

    def reachable(self, a: str, b: str) -> bool: ...

    def deliver(self, sink: Any, sample: Sample) -> bool: ...

    def call_started(self) -> None: ...

    async def delay_call(self, service: str, client: str, servers: list[str]) -> None: ...

    def link_added(self, link: Any) -> None: ...

    def faults_changed(self) -> None: ...

    async def view_started(self, view: Any) -> None: ...

    async def view_closed(self, view: Any) -> None: ...


class ViewProtocol(Protocol):
    """A context's view of the plane's wrapped transport, as its links see it."""

    plane: PlaneProtocol
    inner: Transport

    def forget(self, link: Any) -> None: ...
