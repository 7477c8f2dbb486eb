"""The supervisor of a node: its endpoints and handler tasks, in one place.

Every endpoint of a node (publishers, subscriptions, service servers and clients, and through
them action servers, action clients, ``/rosout`` and the parameter services) is created by
the node's :class:`Supervisor`, the one implementation of
:class:`~aiorobo._endpoint.EndpointOwner`. It:

- creates endpoints while the node runs (``create_publisher`` ...) with names resolved as the
  node resolves them, registers them, and forgets them when they close;
- runs handler tasks in the node's task group, each in a cancel scope of its own (closing the
  node never cancels the body of ``async with node:``), logging a failure with the handler's
  name, or re-raising it when the node's error policy is ``"raise"``;
- on close, cancels the handlers, withdraws every endpoint and names the handlers that did not
  stop within the grace period.

The node it serves is seen through :class:`SupervisedNode`, so that this module does not
depend on :mod:`aiorobo._node`.
"""

from __future__ import annotations

import asyncio
import logging
import os
import sys
from collections.abc import Awaitable, Callable, Coroutine
from typing import TYPE_CHECKING, Any, Literal, Protocol, TypeVar

import anyio
import anyio.abc
import sniffio

from aiorobo._declared import build_into, unbuilt
from aiorobo._errors import ClosedError, NotStartedError
from aiorobo._publisher import Publisher
from aiorobo._service import DEFAULT_CONCURRENCY, Client, ServiceHandler, ServiceServer
from aiorobo._subscription import GenericSubscription, Subscription
from aiorobo._wakeups import IN_FLIGHT
from aiorobo.qos import QoS, as_qos

if TYPE_CHECKING:
    from aiorobo._context import Context
    from aiorobo._endpoint import Endpoint
    from aiorobo.clock import Clock
    from aiorobo.transport._base import Transport

__all__ = ["EXIT_STUCK", "SupervisedNode", "Supervisor"]

M = TypeVar("M")
S = TypeVar("S")
E = TypeVar("E", bound="Endpoint")
T = TypeVar("T")

#: The exit status of a script under :func:`aiorobo.run` whose handlers did not stop in time.
EXIT_STUCK = 3


class SupervisedNode(Protocol):
    """What the supervisor needs of its node."""

    @property
    def fqn(self) -> str:
        """The node's fully qualified name."""
        ...

    @property
    def name(self) -> str:
        """The node's name."""
        ...

    @property
    def namespace(self) -> str:
        """The node's namespace."""
        ...

    @property
    def logger(self) -> logging.Logger:
        """The node's logger."""
        ...

    @property
    def clock(self) -> Clock:
        """The node's ROS clock (sim time when the node follows ``/clock``)."""
        ...

    #: ``"log"`` or ``"raise"``: what a handler failure does
    on_error: Literal["log", "raise"]
    #: seconds closing waits for handlers before naming those that did not stop
    grace_period: float
    #: exit the process with EXIT_STUCK when handlers outlive the grace period
    exit_when_stuck: bool

    def resolve_topic_name(self, topic: str) -> str:
        """Expand and remap a name as the node sees it."""
        ...


class Supervisor:
    """Creates, registers and closes the endpoints of one node and runs its handler tasks."""

    def __init__(self, node: SupervisedNode) -> None:
        self.node = node
        #: ``new`` -> ``running`` -> ``closing`` -> ``closed`` (the node's lifetime)
        self.state: Literal["new", "running", "closing", "closed"] = "new"
        #: the context of the running node
        self.context: Context | None = None
        self.endpoints: list[Endpoint] = []
        self.running_handlers: dict[int, str] = {}
        self._closers: list[Callable[[], None]] = []
        #: what was created before the node started, built when it starts
        self._declared: list[Callable[[], None]] = []
        self._task_group: anyio.abc.TaskGroup | None = None
        #: handler tasks spawned that have not started yet (counted in flight meanwhile)
        self._unstarted = 0
        self._handler_scopes: set[anyio.CancelScope] = set()
        self._cancelling = False

    # -- EndpointOwner -----------------------------------------------------------------------

    @property
    def node_name(self) -> str:
        """The name of the node."""
        return self.node.name

    @property
    def node_namespace(self) -> str:
        """The namespace of the node."""
        return self.node.namespace

    @property
    def fqn(self) -> str:
        """The fully qualified name of the node."""
        return self.node.fqn

    @property
    def logger(self) -> logging.Logger:
        """The node's logger."""
        return self.node.logger

    @property
    def transport(self) -> Transport:
        """The transport endpoints are created on (the context's)."""
        return self._context().transport

    @property
    def clock(self) -> Clock:
        """The clock of the node's context: source stamps and QoS timing."""
        return self._context().clock

    def _context(self) -> Context:
        if self.context is None:
            raise ClosedError(self.not_running_message())
        return self.context

    @property
    def ros_clock(self) -> Clock:
        """The node's ROS clock (sim time when ``use_sim_time`` is set)."""
        return self.node.clock

    @property
    def running(self) -> bool:
        """True while the node runs."""
        return self.state == "running"

    def resolve(self, name: str) -> str:
        """Expand and remap ``name`` as the node sees it."""
        return self.node.resolve_topic_name(name)

    def require_running(self) -> None:
        """Raise NotStartedError before the node starts, ClosedError once it closes."""
        if self.state == "new":
            raise NotStartedError(self.not_running_message())
        if self.state != "running":
            raise ClosedError(self.not_running_message())

    def not_running_message(self) -> str:
        """Why the node cannot do this now."""
        if self.state in ("closing", "closed"):
            return f"node {self.node.fqn} is closed"
        return (
            f"node {self.node.fqn} has not started: use `async with node:`, "
            "`await node.start()` or `aiorobo.run(node)` first (endpoints created before it "
            "starts work once it runs)"
        )

    def register(self, endpoint: Endpoint) -> None:
        """Own ``endpoint``: it closes with the node."""
        self.endpoints.append(endpoint)

    def forget(self, endpoint: Endpoint) -> None:
        """Stop owning ``endpoint`` (it closed)."""
        if endpoint in self.endpoints:
            self.endpoints.remove(endpoint)

    def spawn(self, fn: Callable[[], Awaitable[Any]], name: str) -> None:
        """Run ``fn()`` as a handler task of the node (named ``name`` in logs). Once the node
        has closed its task group (a request or goal that arrives while it shuts down), nothing
        new starts: the work is dropped and logged, and its endpoint is going away anyway."""
        if self._task_group is None:
            self.node.logger.debug("node %s is closed: %s not started", self.node.fqn, name)
            return
        self._unstarted += 1
        IN_FLIGHT.pending += 1  # ready to run: until it starts (see aiorobo._wakeups)
        self._task_group.start_soon(self._guard, fn, name, name=f"{self.node.fqn}:{name}")

    def spawn_monitor(self, coro: Coroutine[Any, Any, None], name: str) -> None:
        """Run ``coro`` as a handler task; close it unrun if the node is not running."""

        async def run() -> None:
            await coro

        if self._task_group is None:
            coro.close()
            return
        self.spawn(run, name)

    def on_close(self, closer: Callable[[], None]) -> None:
        """Call ``closer()`` when the node closes (after its endpoints)."""
        self._closers.append(closer)

    # -- the one endpoint creation path ------------------------------------------------------

    def create_publisher(
        self,
        msg_type: type[M],
        topic: str,
        qos: QoS | int | None = None,
        *,
        cls: type[Publisher[Any]] = Publisher,
    ) -> Publisher[M]:
        """A publisher of ``msg_type`` on ``topic`` (an int QoS is a KEEP_LAST depth);
        ``cls`` is the Publisher class to make (a subclass taking the same arguments)."""
        profile = as_qos(qos)
        return self.make(cls, lambda: (msg_type, self.resolve(topic), profile))

    def create_subscription(
        self, msg_type: type[M], topic: str, qos: QoS | int | None = None
    ) -> Subscription[M]:
        """A subscription to ``topic``: an async iterator of ``msg_type`` messages."""
        profile = as_qos(qos)
        return self.make(Subscription, lambda: (msg_type, self.resolve(topic), profile))

    def create_generic_subscription(
        self, topic: str, type_name: str | None = None, qos: QoS | int | None = None
    ) -> GenericSubscription:
        """A subscription yielding raw CDR bytes and the type name, for any type."""
        profile = as_qos(qos)
        return self.make(GenericSubscription, lambda: (self.resolve(topic), profile, type_name))

    def create_service(
        self,
        srv_type: type[S],
        name: str,
        handler: ServiceHandler,
        *,
        qos: QoS | int | None = None,
        concurrency: int = DEFAULT_CONCURRENCY,
    ) -> ServiceServer[S]:
        """A server of ``name`` answering with ``handler``."""
        profile = _service_qos(qos)
        return self.make(
            ServiceServer, lambda: (srv_type, self.resolve(name), handler, profile, concurrency)
        )

    def create_client(
        self,
        srv_type: type[S],
        name: str,
        *,
        qos: QoS | int | None = None,
        reply_timeout: float | None = None,
    ) -> Client[S]:
        """A client of ``name`` (``reply_timeout``: as :meth:`Node.create_client`)."""
        profile = _service_qos(qos)
        return self.make(
            Client, lambda: (srv_type, self.resolve(name), profile), reply_timeout=reply_timeout
        )

    def make(
        self,
        cls: Callable[..., T],
        arguments: Callable[[], tuple[Any, ...]],
        *,
        owned: bool = True,
        **options: Any,
    ) -> T:
        """An endpoint ``cls(self, *arguments(), **options)``, registered if ``owned``
        (actions own the endpoints they create instead). While the node runs it is built now;
        created before the node starts (the rclpy habit of creating endpoints in a node
        class's ``__init__``) it is returned unbuilt and built when the node starts, before
        any handler runs, with names resolved then (:meth:`build_declared`); using it earlier
        raises :class:`~aiorobo.NotStartedError`."""
        if self.state != "new":
            self.require_running()
            endpoint = cls(self, *arguments(), **options)
            if owned:
                self.register(endpoint)  # type: ignore[arg-type]
            return endpoint
        kind: Any = cls
        endpoint_: T = unbuilt(kind, self.node)

        def build() -> None:
            build_into(endpoint_, kind, self, *arguments(), **options)
            if owned:
                self.register(endpoint_)  # type: ignore[arg-type]

        self._declared.append(build)
        return endpoint_

    def when_running(self, action: Callable[[], None]) -> None:
        """Do ``action()`` now if the node runs, else when it starts (with the endpoints
        created before it started)."""
        if self.state == "new":
            self._declared.append(action)
        else:
            self.require_running()
            action()

    def build_declared(self) -> None:
        """Build what was created before the node started, in creation order (called once,
        when the node starts, before any handler runs)."""
        declared, self._declared = self._declared, []
        for build in declared:
            build()

    # -- the node's lifetime -----------------------------------------------------------------

    async def open(self, context: Context) -> None:
        """Start supervising on ``context``: open the task group handlers run in."""
        self.context = context
        self._task_group = anyio.create_task_group()
        await self._task_group.__aenter__()
        self.state = "running"

    @property
    def has_tasks(self) -> bool:
        """True while the task group is open (from start until the node's block exits)."""
        return self._task_group is not None

    def cancel_handlers(self) -> None:
        """Cancel every handler task (each runs in a scope of its own, so that the body of
        ``async with node:`` is never cancelled by closing the node)."""
        self._cancelling = True
        for scope in list(self._handler_scopes):
            scope.cancel()

    def release(self) -> None:
        """Withdraw every endpoint and run the closers."""
        for endpoint in list(self.endpoints):
            endpoint.close()
        closers, self._closers = self._closers, []
        for closer in closers:
            closer()

    async def close(self, exc_type: Any, exc: Any, tb: Any) -> bool:
        """Cancel the handlers and wait for them (naming those that outlive the grace period);
        False if the task group was not open."""
        task_group, self._task_group = self._task_group, None
        if task_group is None:
            return False
        self.cancel_handlers()
        watchdog = self._start_watchdog()
        try:
            await task_group.__aexit__(exc_type, exc, tb)
        except BaseExceptionGroup as group:
            failures = [
                e for e in group.exceptions if not isinstance(e, anyio.get_cancelled_exc_class())
            ]
            if len(failures) == 1:
                raise failures[0] from None
            raise
        finally:
            watchdog.cancel()
            # tasks cancelled before their first step never ran _guard: not in flight any more
            IN_FLIGHT.pending -= self._unstarted
            self._unstarted = 0
        return True

    async def _guard(self, fn: Callable[[], Awaitable[Any]], name: str) -> None:
        self._unstarted -= 1
        IN_FLIGHT.pending -= 1
        key = id(fn) ^ id(name)
        self.running_handlers[key] = name
        with anyio.CancelScope() as scope:
            if self._cancelling:  # the node closed before this task started: run its cleanup
                scope.cancel()
            self._handler_scopes.add(scope)
            try:
                await fn()
            except Exception:
                if self.node.on_error == "raise":
                    raise
                self.node.logger.exception("handler %s of node %s failed", name, self.node.fqn)
            finally:
                self._handler_scopes.discard(scope)
                self.running_handlers.pop(key, None)

    def _start_watchdog(self) -> anyio.CancelScope:
        """After the grace period, name the handlers that did not stop (a deadline on the
        event loop, outside the node's task group). Under :func:`aiorobo.run` the process then
        exits with status :data:`EXIT_STUCK`, so that a script always ends within the grace
        period; elsewhere (tests, notebooks) the node keeps waiting for them."""
        scope = anyio.CancelScope()
        running = self.running_handlers
        logger = self.node.logger
        grace = self.node.grace_period
        fqn = self.node.fqn
        exit_when_stuck = self.node.exit_when_stuck

        async def watch() -> None:
            with scope:
                await anyio.sleep(grace)
                if running:
                    logger.error(
                        "node %s: handler(s) %s did not stop within the %.1f s grace period",
                        fqn,
                        ", ".join(sorted(running.values())),
                        grace,
                    )
                    if exit_when_stuck:
                        for handler in logging.getLogger().handlers + logger.handlers:
                            handler.flush()
                        sys.stderr.flush()
                        os._exit(EXIT_STUCK)

        backend = sniffio.current_async_library()
        if backend == "asyncio":
            asyncio.get_running_loop().create_task(watch())
        else:  # trio: a system task outlives nothing it should not
            import trio

            trio.lowlevel.spawn_system_task(watch)
        return scope


def _service_qos(qos: QoS | int | None) -> QoS:
    return QoS.services_default() if qos is None else as_qos(qos)
