"""What every endpoint shares: its owner, graph identity, QoS events, and their monitors.

:class:`Endpoint` is the base of publishers, subscriptions, service servers and clients: the
endpoint's graph record (:class:`~aiorobo.transport._graph.EndpointInfo`), its queue of QoS
events, waiting for matches, and the deadline and liveliness watchers that run on the owner's
clock.

An endpoint sees its node only through :class:`EndpointOwner` (implemented once, by the
node's :class:`~aiorobo._supervisor.Supervisor`): the transport to open links on, the clock
and logger to use, tasks to spawn, and ``register``/``forget`` for its lifetime. It never
touches the node itself.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import AsyncIterator, Awaitable, Callable, Coroutine
from typing import TYPE_CHECKING, Any, Protocol

import anyio

from aiorobo._channel import Channel
from aiorobo._errors import ClosedError
from aiorobo.clock import Clock, SystemClock
from aiorobo.events import (
    DeadlineMissed,
    EndpointEvent,
    EndpointInfo,
    EndpointKind,
    IncompatibleQoS,
    IncompatibleType,
    RemoteLiveliness,
)
from aiorobo.qos import QoS
from aiorobo.transport import Codec, EndpointSpec, new_gid

if TYPE_CHECKING:
    from aiorobo.transport import Transport

__all__ = [
    "Endpoint",
    "EndpointOwner",
    "message_codec",
    "now_function",
    "type_name_of",
    "wait_until",
    "watch_period",
]

_EVENT_QUEUE_DEPTH = 100
#: what each kind of endpoint matches with, as log lines name it
_COUNTERPART = {
    EndpointKind.PUBLISHER: "subscription",
    EndpointKind.SUBSCRIPTION: "publisher",
    EndpointKind.SERVICE: "client",
    EndpointKind.CLIENT: "server",
}


class EndpointOwner(Protocol):
    """What an endpoint needs of the node that owns it."""

    @property
    def node(self) -> Any:
        """The node itself, opaque to the endpoint (``endpoint.node``, for applications and
        for subclasses such as lifecycle publishers)."""
        ...

    @property
    def node_name(self) -> str:
        """The owning node's name (for the graph)."""
        ...

    @property
    def node_namespace(self) -> str:
        """The owning node's namespace (for the graph)."""
        ...

    @property
    def transport(self) -> Transport:
        """The transport links are opened on."""
        ...

    @property
    def clock(self) -> Clock:
        """The clock of source stamps and QoS timing (the context's)."""
        ...

    @property
    def logger(self) -> logging.Logger:
        """Where the endpoint logs."""
        ...

    @property
    def running(self) -> bool:
        """True while the owner runs (endpoints are created only then)."""
        ...

    def resolve(self, name: str) -> str:
        """Expand and remap a topic or service name as the owner sees it."""
        ...

    def spawn(self, fn: Callable[[], Awaitable[Any]], name: str) -> None:
        """Run ``fn()`` as one of the owner's handler tasks, named ``name`` in logs."""
        ...

    def spawn_monitor(self, coro: Coroutine[Any, Any, None], name: str) -> None:
        """Run ``coro`` as a handler task (closed unrun if the owner is not running)."""
        ...

    def register(self, endpoint: Endpoint) -> None:
        """Own ``endpoint``: it is closed when the owner closes."""
        ...

    def forget(self, endpoint: Endpoint) -> None:
        """Stop owning ``endpoint`` (it closed)."""
        ...


class Endpoint:
    """What publishers and subscriptions share: graph identity, events and their monitors."""

    kind: EndpointKind

    def __init__(
        self, owner: EndpointOwner, msg_type: Any, name: str, qos: QoS, type_name: str
    ) -> None:
        self.owner = owner
        self.msg_type = msg_type
        self.qos = qos
        self.gid = new_gid()
        self.info = EndpointInfo(
            kind=self.kind,
            name=name,
            type_name=type_name,
            type_hash=getattr(msg_type, "__ros_hash__", "") if msg_type is not None else "",
            qos=qos,
            node_name=owner.node_name,
            node_namespace=owner.node_namespace,
            gid=self.gid,
        )
        self._events: Channel[EndpointEvent] = Channel(_EVENT_QUEUE_DEPTH)
        self._closed = False
        self.deadline_missed = 0
        self.incompatible: list[EndpointEvent] = []
        self._change: anyio.Event | None = None  # set on the next event (for waiters)
        #: the exception that stopped this endpoint's handler, if one did (see :meth:`fail`)
        self.failure: BaseException | None = None
        self._close_callbacks: list[Callable[[], object]] = []

    @property
    def node(self) -> Any:
        """The node this endpoint belongs to."""
        return self.owner.node

    @property
    def topic(self) -> str:
        """The fully qualified topic name."""
        return self.info.name

    @property
    def closed(self) -> bool:
        """True once closed (explicitly, or with its node)."""
        return self._closed

    def _spec(self) -> EndpointSpec:
        return EndpointSpec(self.info, self._on_event, message=message_codec(self.msg_type))

    def _adopt_wire_gid(self, link: object) -> None:
        """Use the GID the transport puts on the wire (rmw_zenoh derives it from the
        endpoint's liveliness token), so that ``gid``, the graph and ``with_info()`` agree."""
        wire = getattr(link, "gid", None)
        if isinstance(wire, bytes) and wire != self.gid:
            self.gid = wire
            self.info = dataclasses.replace(self.info, gid=wire)

    def _on_event(self, event: EndpointEvent) -> None:
        if isinstance(event, (IncompatibleQoS, IncompatibleType)):
            self.incompatible.append(event)
            self._log_incompatible(event)
        if not isinstance(event, RemoteLiveliness):  # internal: becomes LivelinessChanged
            self._events.push(event)
        self._matched_changed(event)
        self._wake_waiters()

    def _wake_waiters(self) -> None:
        change, self._change = self._change, None
        if change is not None:
            change.set()

    def _matched_changed(self, event: EndpointEvent) -> None:
        """Hook for subclasses."""

    def _log_incompatible(self, event: IncompatibleQoS | IncompatibleType) -> None:
        other = _COUNTERPART[self.kind]
        if isinstance(event, IncompatibleQoS):
            why = f"incompatible QoS ({event.policy.name}: {event.reason})"
        else:
            why = event.reason or f"another type ({event.remote.type_name})"
        self.owner.logger.warning(
            "%s on %s found a %s of node %s with %s; they do not connect",
            self.kind.value,
            self.topic,
            other,
            event.remote.node_fqn,
            why,
        )

    def events(self) -> AsyncIterator[EndpointEvent]:
        """QoS events of this endpoint (matched, incompatible QoS/type, deadline, liveliness).

        Events are kept in a KEEP_LAST(100) queue from the endpoint's creation on.
        """
        return self._iterate_events()

    async def _iterate_events(self) -> AsyncIterator[EndpointEvent]:
        while True:
            try:
                yield await self._events.get()
            except ClosedError:
                return

    def _emit(self, event: EndpointEvent) -> None:
        self._events.push(event)

    def _check_open(self) -> None:
        if self._closed:
            raise ClosedError(f"the {self.kind.value} on {self.topic} is closed")

    def _close_events(self) -> None:
        self._closed = True
        self._events.close()
        self._wake_waiters()
        callbacks, self._close_callbacks = self._close_callbacks, []
        for callback in callbacks:
            callback()

    def add_close_callback(self, callback: Callable[[], object]) -> None:
        """Call ``callback()`` once when the endpoint closes (explicitly or with its node)."""
        if self._closed:
            callback()
        else:
            self._close_callbacks.append(callback)

    def close(self) -> None:
        """Withdraw the endpoint (also done when its node closes)."""
        raise NotImplementedError

    def fail(self, error: BaseException) -> None:
        """Record that the handler driving this endpoint failed with ``error``, and withdraw
        the endpoint, so that the graph no longer counts it (a dead subscription is no
        reader). :attr:`failure` keeps the error."""
        self.failure = error
        self.close()


async def watch_period(
    endpoint: Endpoint,
    period: int,
    event_type: type[Any],
    last_activity: Callable[[], int],
    on_missed: Callable[[], None] | None = None,
) -> None:
    """Emit ``event_type`` each time ``period`` ns pass with no activity (DDS deadline and
    lease semantics: the period restarts at every message)."""
    clock = endpoint.owner.clock
    count = 0
    missed_since = last_activity()
    due = missed_since + period
    while not endpoint.closed:
        await clock.sleep_until_ns(due)
        last = last_activity()
        if last > missed_since:
            missed_since = last
            due = last + period
            continue
        count += 1
        if event_type is DeadlineMissed:
            endpoint.deadline_missed = count
        endpoint._emit(event_type(count, 1))
        if on_missed is not None:
            on_missed()
        due += period


async def wait_until(
    condition: Callable[[], bool], endpoint: Endpoint, timeout: float | None
) -> bool:
    """Wait until ``condition()`` holds, re-checking at each event of the endpoint; False on
    timeout (ClosedError if the endpoint closes meanwhile)."""
    with anyio.move_on_after(timeout):
        while not condition():
            endpoint._check_open()
            if endpoint._change is None:
                endpoint._change = anyio.Event()
            await endpoint._change.wait()
        return True
    return False


def now_function(clock: Clock) -> Callable[[], int]:
    """The cheapest callable that reads ``clock`` (the builtin itself for the system clock)."""
    if type(clock) is SystemClock:
        return time.time_ns
    return clock.now_ns


def message_codec(msg_type: Any) -> Codec:
    """How a transport encodes and decodes values of ``msg_type`` (CDR)."""
    from aiorobo.codec import deserialize, serialize

    def decode(data: bytes) -> Any:
        return deserialize(data, msg_type)

    return Codec(
        serialize,
        decode,
        getattr(msg_type, "__ros_spec__", None),
        str(getattr(msg_type, "__ros_hash__", "") or ""),
    )


def type_name_of(msg_type: Any) -> str:
    name = getattr(msg_type, "__ros_type__", None)
    if isinstance(name, str):
        return name
    return f"{msg_type.__module__}/{msg_type.__qualname__}"
