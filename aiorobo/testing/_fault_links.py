"""The fault layer's side of each endpoint: links that delegate to the wrapped transport's.

Every link created through a :class:`~aiorobo.testing.FaultTransport` wraps the link of the
transport underneath and sits between it and the runtime:

- a subscription's samples reach the runtime's queue through a :class:`FaultSink`, which asks
  the fault plane what to do with each one (deliver, drop and count, delay, duplicate,
  reorder); with no fault in force it is bypassed entirely (see :class:`FaultPublisher`);
- every link filters the ``Matched`` events of the wrapped one through :class:`Peers`, so that
  across a partition both sides see their peers go (and come back when it heals);
- a crash closes the wrapped links of the crashed node (:meth:`FaultLink.kill`), as a killed
  process would, and a restore creates them again from the same specs (:meth:`FaultLink.revive`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import anyio

from aiorobo._errors import ServiceUnavailable, WouldBlock
from aiorobo.events import EndpointEvent, Matched
from aiorobo.qos import Reliability
from aiorobo.testing._fault_protocols import ViewProtocol
from aiorobo.transport import (
    ClientLink,
    EndpointSpec,
    PublisherLink,
    RequestHandler,
    Sample,
    ServiceLink,
    Sink,
    SubscriptionLink,
)
from aiorobo.transport._graph import EndpointInfo

__all__ = [
    "FaultClient",
    "FaultLink",
    "FaultPublisher",
    "FaultServer",
    "FaultSink",
    "FaultSubscription",
    "Peers",
]


class Peers:
    """The remote endpoints a link is matched with, and which of them the fault plane lets it
    see; turns the wrapped link's ``Matched`` events into the ones the runtime receives."""

    def __init__(self, link: FaultLink) -> None:
        self.link = link
        self.remotes: dict[bytes, EndpointInfo] = {}
        self.shown: set[bytes] = set()

    def visible(self, remote: EndpointInfo) -> bool:
        return self.link.view.plane.reachable(self.link.node, remote.node_fqn)

    def on_event(self, event: EndpointEvent) -> None:
        """An event from the wrapped link: pass it on, with matches across a fault hidden."""
        if not isinstance(event, Matched):
            self.link.emit(event)
            return
        remote = event.remote
        if event.change > 0:
            self.remotes[remote.gid] = remote
            if self.visible(remote):
                self.shown.add(remote.gid)
                self.link.emit(Matched(len(self.shown), 1, remote))
        else:
            self.remotes.pop(remote.gid, None)
            if remote.gid in self.shown:
                self.shown.discard(remote.gid)
                self.link.emit(Matched(len(self.shown), -1, remote))

    def refresh(self) -> None:
        """Show or hide peers after the faults in force changed."""
        for gid, remote in list(self.remotes.items()):
            seen = self.visible(remote)
            if seen and gid not in self.shown:
                self.shown.add(gid)
                self.link.emit(Matched(len(self.shown), 1, remote))
            elif not seen and gid in self.shown:
                self.shown.discard(gid)
                self.link.emit(Matched(len(self.shown), -1, remote))

    def forget_all(self) -> None:
        """The link died: every peer goes."""
        for gid in list(self.shown):
            self.shown.discard(gid)
            self.link.emit(Matched(len(self.shown), -1, self.remotes[gid]))
        self.remotes.clear()

    def count(self) -> int:
        return len(self.shown)


class FaultLink:
    """What every wrapped link shares: its spec, node, peers, and death and revival."""

    inner: Any

    def __init__(self, view: ViewProtocol, spec: EndpointSpec) -> None:
        self.view = view
        self.spec = spec
        self.info: EndpointInfo = spec.info
        self.node = spec.info.node_fqn
        self.peers = Peers(self)
        self.closed = False
        self.inner_spec = dataclasses.replace(spec, on_event=self.peers.on_event)

    @property
    def dead(self) -> bool:
        return self.inner is None

    def emit(self, event: EndpointEvent) -> None:
        if not self.closed:
            self.spec.on_event(event)

    def open_inner(self) -> Any:
        """Create the wrapped link (subclasses)."""
        raise NotImplementedError

    def kill(self) -> None:
        """The node crashed: close the wrapped link as a killed process would."""
        inner, self.inner = self.inner, None
        if inner is not None:
            self.before_kill()
            inner.close()
            self.peers.forget_all()

    def before_kill(self) -> None:
        """Subclasses: what happens just before the wrapped link closes."""

    def revive(self) -> None:
        """The node came back: create the wrapped link again."""
        if self.inner is None and not self.closed:
            self.inner = self.open_inner()
            self.after_revive()

    def after_revive(self) -> None:
        """Subclasses: what happens once the wrapped link exists again."""

    def close(self) -> None:
        """The runtime closed the endpoint."""
        if self.closed:
            return
        inner, self.inner = self.inner, None
        if inner is not None:
            inner.close()
        self.closed = True
        self.view.forget(self)

    @property
    def gid(self) -> bytes:
        """The GID the wrapped transport uses (rmw_zenoh derives its own)."""
        wire = getattr(self.inner, "gid", None)
        return wire if isinstance(wire, bytes) else self.info.gid


# -- topics -----------------------------------------------------------------------------------


class FaultSink:
    """Where the wrapped transport delivers one subscription's samples: asks the fault plane
    what happens to each, then hands it to the runtime's queue (``target``)."""

    def __init__(self, link: FaultSubscription, target: Sink) -> None:
        self.link = link
        self.target = target
        self.plane = link.view.plane
        self.reliable = link.info.qos.reliability is Reliability.RELIABLE
        self._refused: Sample | None = None

    @property
    def closed(self) -> bool:
        return self.target.closed

    def offer(self, sample: Sample) -> bool:
        """Deliver, drop, delay, duplicate or reorder ``sample``; False only when a KEEP_ALL
        queue is full and the sample was to go in now."""
        if self.plane.idle:
            return self.arrive(sample)
        return self.plane.deliver(self, sample)

    def arrive(self, sample: Sample) -> bool:
        """Hand ``sample`` to the runtime's queue now (False: a full KEEP_ALL queue refused it,
        and :meth:`put` will wait for room for it)."""
        if self.target.offer(sample):
            return True
        self._refused = sample
        return False

    def arrive_late(self, sample: Sample) -> None:
        """Hand a delayed or reordered ``sample`` to the runtime's queue; a full KEEP_ALL queue
        loses it (counted)."""
        if not self.closed and not self.target.offer(sample):
            self.count_lost(1)

    def room(self) -> int:
        return max(0, self.target.room()) if self.link.info.qos.keep_all else 1 << 30

    def count_lost(self, n: int = 1) -> None:
        self.target.count_lost(n)

    async def put(self, sample: Sample) -> None:
        """Deliver ``sample`` waiting for room; a sample that :meth:`offer` just refused (a
        full KEEP_ALL queue) waits for room without the faults being applied to it again."""
        if sample is self._refused or self.plane.idle or not self.plane.deliver(self, sample):
            self._refused = None
            await self.target.put(sample)


class FaultSubscription(FaultLink, SubscriptionLink):
    """A subscription whose samples pass through a :class:`FaultSink`."""

    def __init__(self, view: ViewProtocol, spec: EndpointSpec, target: Sink) -> None:
        super().__init__(view, spec)
        self.sink = FaultSink(self, target)
        self.inner: SubscriptionLink | None = None
        if not view.plane.crashed(self.node):
            self.inner = self.open_inner()

    def open_inner(self) -> SubscriptionLink:
        # the wrapped link delivers into the fault sink; closing it (a crash) leaves the
        # runtime's queue open, as the contract says
        return self.view.inner.create_subscription(self.inner_spec, self.sink)

    def matched_count(self) -> int:
        return self.peers.count()


class FaultPublisher(FaultLink, PublisherLink):
    """A publisher that records what it sends (flight recorder) and drops it while its node is
    crashed.

    With no fault in force and nothing recorded, its direct sink is the runtime queue of its
    only peer itself, so the fault layer costs nothing on the zero-copy path; otherwise it is
    that peer's :class:`FaultSink` (or none, while recording, so that every sample goes
    through :meth:`send_nowait` once).
    """

    def __init__(self, view: ViewProtocol, spec: EndpointSpec) -> None:
        super().__init__(view, spec)
        self.topic = spec.info.name
        self.inner: PublisherLink | None = None
        if not view.plane.crashed(self.node):
            self.inner = self.open_inner()

    def open_inner(self) -> PublisherLink:
        inner = self.view.inner.create_publisher(self.inner_spec)
        inner.on_direct_change = self.refresh_direct
        return inner

    def after_revive(self) -> None:
        self.refresh_direct()

    def before_kill(self) -> None:
        self.set_direct(None)

    def refresh_direct(self) -> None:
        """Recompute the direct sink (the wrapped link's changed, or the faults did)."""
        inner = self.inner
        found = inner.direct if inner is not None else None
        plane = self.view.plane
        direct: Sink | None = None
        if isinstance(found, FaultSink) and not plane.recording:
            direct = found.target if plane.idle else found
        if direct is not self.direct:
            self.set_direct(direct)

    @property
    def blocking(self) -> bool:  # type: ignore[override]
        return self.inner is not None and self.inner.blocking

    def _record(self, sample: Sample) -> None:
        recorder = self.view.plane.recorder
        if recorder is not None:
            recorder.message(self.topic, self.info, sample)

    def send_nowait(self, sample: Sample) -> None:
        self._record(sample)
        if self.inner is not None:
            self.inner.send_nowait(sample)

    def try_send(self, sample: Sample) -> bool:
        if self.inner is None:
            self._record(sample)
            return True
        try:
            sent = self.inner.try_send(sample)
        except WouldBlock:
            return False
        if sent:
            self._record(sample)
        return sent

    async def send(self, sample: Sample) -> None:
        self._record(sample)
        if self.inner is not None:
            await self.inner.send(sample)

    def matched_count(self) -> int:
        return self.peers.count()

    def set_alive(self, alive: bool) -> None:
        if self.inner is not None:
            self.inner.set_alive(alive)


# -- services ---------------------------------------------------------------------------------


class FaultServer(FaultLink, ServiceLink):
    """A service server; while its node is crashed it does not exist for anyone."""

    def __init__(self, view: ViewProtocol, spec: EndpointSpec, handler: RequestHandler) -> None:
        super().__init__(view, spec)
        self.handler = handler
        self.inner: ServiceLink | None = None
        if not view.plane.crashed(self.node):
            self.inner = self.open_inner()

    def open_inner(self) -> ServiceLink:
        return self.view.inner.create_service(self.inner_spec, self.handler)


class _Call:
    """One pending request of a client, cut short by a fault with :attr:`reason`."""

    __slots__ = ("reason", "scope")

    def __init__(self) -> None:
        self.scope = anyio.CancelScope()
        self.reason: str | None = None

    def cut(self, reason: str) -> None:
        if self.reason is None:
            self.reason = reason
            self.scope.cancel()


class FaultClient(FaultLink, ClientLink):
    """A service client: its calls fail with ServiceUnavailable when a fault cuts them off
    from every server, and service rules delay or lose its requests."""

    def __init__(self, view: ViewProtocol, spec: EndpointSpec) -> None:
        super().__init__(view, spec)
        self.calls: set[_Call] = set()
        self.inner: ClientLink | None = None
        if not view.plane.crashed(self.node):
            self.inner = self.open_inner()

    def open_inner(self) -> ClientLink:
        return self.view.inner.create_client(self.inner_spec)

    def server_count(self) -> int:
        return self.peers.count()

    def pending_count(self) -> int:
        return len(self.calls)

    def cut_calls(self, reason: str) -> None:
        """Fail every pending call with ServiceUnavailable(reason)."""
        for call in list(self.calls):
            call.cut(reason)

    def before_kill(self) -> None:
        self.cut_calls(f"the node {self.node} crashed")

    def servers_gone(self) -> bool:
        """True when the wrapped client has servers but the faults hide every one."""
        return bool(self.peers.remotes) and not self.peers.shown

    async def request(self, payload: Any, sequence_number: int) -> Any:
        name = self.info.name
        if self.inner is None:
            raise ServiceUnavailable(f"the node {self.node} of this client crashed")
        if self.servers_gone():
            raise ServiceUnavailable(f"no server of {name} is reachable (a partition)")
        plane = self.view.plane
        servers = [r.node_fqn for r in self.peers.remotes.values()]
        call = _Call()
        self.calls.add(call)
        plane.call_started()
        try:
            with call.scope:
                await plane.delay_call(name, self.node, servers)
                inner = self.inner
                if inner is None:
                    raise ServiceUnavailable(f"the node {self.node} of this client crashed")
                result = await inner.request(payload, sequence_number)
            if call.reason is not None:
                raise ServiceUnavailable(f"call to {name} failed: {call.reason}")
            return result
        finally:
            self.calls.discard(call)


#: what creates one kind of wrapped link
LinkFactory = Callable[[], FaultLink]
