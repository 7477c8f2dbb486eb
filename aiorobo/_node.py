"""Node: a thin facade over a supervisor of endpoints and tasks, parameters, a clock and a logger.

Declare endpoints with decorators (``@node.publisher``, ``@node.subscription``,
``@node.timer``) or create them once the node runs (``node.create_publisher`` ...). A node runs
inside ``async with node:`` (any backend), after ``await node.start()`` (asyncio, for
notebooks), or under :func:`aiorobo.run`. It binds to its context when it starts: the one given
to it (``Node(..., context=ctx)`` or :meth:`Node.bind`), or the default context of the running
event loop.

What a node composes:

- a :class:`~aiorobo._supervisor.Supervisor`: the one path by which its endpoints are created,
  its handler tasks, and closing them all;
- its :class:`~aiorobo.params.ParameterStore` and its ROS arguments (:meth:`Node.apply_args`);
- its :class:`~aiorobo._builtin_services.BuiltinServices` (parameter services, ``/rosout``,
  logger levels);
- its clock: the context's, or sim time from ``/clock``.
"""

from __future__ import annotations

import asyncio
import dataclasses
import inspect
import logging
from collections.abc import AsyncIterator, Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal, TypeVar

import anyio
import sniffio

from aiorobo import names
from aiorobo._builtin_services import BuiltinServices
from aiorobo._console import attach_console
from aiorobo._context import Context, default_context
from aiorobo._duplicates import DuplicateWarnings
from aiorobo._errors import AioroboError, ClosedError, NotStartedError, ParameterError
from aiorobo._handlers import check_handler, declared_methods
from aiorobo._publisher import Publisher
from aiorobo._registry import as_message_type
from aiorobo._service import DEFAULT_CONCURRENCY, ServiceHandler
from aiorobo._supervisor import EXIT_STUCK, Supervisor
from aiorobo._timer import Timer, wait_for_activity
from aiorobo.args import RosArgs, parse_ros_args
from aiorobo.clock import Clock, ManualClock, Rate
from aiorobo.graph import Graph
from aiorobo.params import ParameterStore
from aiorobo.qos import QoS
from aiorobo.transport._graph import NodeInfo

if TYPE_CHECKING:
    from aiorobo._service import Client, ServiceServer
    from aiorobo._subscription import GenericSubscription, Subscription
    from aiorobo.actions._client import ActionClient
    from aiorobo.actions._server import ActionServer
    from aiorobo.params._services import RemoteParameters

__all__ = ["DEFAULT_GRACE_PERIOD", "EXIT_STUCK", "Node", "Timer"]

M = TypeVar("M")
S = TypeVar("S")
A = TypeVar("A")
F = TypeVar("F", bound=Callable[..., Any])
NS = 1_000_000_000
ErrorPolicy = Literal["log", "raise"]

#: How long closing a node waits for its handlers before naming the ones that did not stop.
DEFAULT_GRACE_PERIOD = 2.0


def node_logger(fqn: str) -> logging.Logger:
    """The logger of the node ``fqn`` (``/robot1/talker`` -> ``robot1.talker``), printing on
    the console as rclpy's do."""
    logger = logging.getLogger(fqn.lstrip("/").replace("/", "."))
    attach_console(logger)
    return logger


class _Declaration:
    """An endpoint declared with a decorator, created when the node starts."""

    def __init__(self, kind: str, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
        self.kind = kind
        self.fn = fn
        self.args = args
        self.name = getattr(fn, "__qualname__", repr(fn))


class Node:
    """A ROS 2-style node: ``Node(name, namespace="", *, context=None, ...)``.

    - ``parameter_overrides``: values that win over declared defaults;
    - ``args``: ROS-style arguments (``["--ros-args", "-r", "chatter:=talk", "-p", "x:=1"]``);
    - ``on_error``: ``"log"`` (default: a failing handler is logged with its name and the node
      keeps its other handlers) or ``"raise"`` (any handler failure cancels the node and is
      re-raised from ``async with`` / :func:`aiorobo.run`);
    - ``use_sim_time``: follow ``/clock`` (also a parameter, as in rclpy);
    - ``parameter_services``: serve the parameter and logger-level services and publish
      ``/parameter_events`` and ``/rosout``, as every rclpy node does (default True).
    """

    #: The class :meth:`create_publisher` and ``@node.publisher`` make (a Publisher subclass
    #: taking the same arguments). Managed nodes make publishers that deliver only while
    #: Active (:class:`aiorobo.lifecycle.LifecyclePublisher`).
    publisher_class: type[Publisher[Any]] = Publisher

    def __init__(
        self,
        name: str,
        namespace: str = "",
        *,
        context: Context | None = None,
        parameter_overrides: Mapping[str, Any] | None = None,
        args: Sequence[str] | None = None,
        on_error: ErrorPolicy = "log",
        use_sim_time: bool | None = None,
        grace_period: float = DEFAULT_GRACE_PERIOD,
        parameter_services: bool = True,
    ) -> None:
        if on_error not in ("log", "raise"):
            raise ValueError(f"on_error must be 'log' or 'raise', not {on_error!r}")
        self._ros_args: RosArgs = parse_ros_args(list(args) if args is not None else [])
        self._base_name = names.validate_node_name(name)
        self._base_namespace = names.validate_namespace(namespace)
        self._name, self._namespace = self._ros_args.resolve_node(
            self._base_name, self._base_namespace
        )
        self._requested_context = context
        self._context: Context | None = None
        #: ``"log"`` or ``"raise"``: what a handler failure does (see the class)
        self.on_error: ErrorPolicy = on_error
        #: seconds closing waits for handlers before naming those that did not stop
        self.grace_period = grace_period
        #: exit the process with :data:`EXIT_STUCK` when handlers outlive the grace period
        #: (set by :func:`aiorobo.run`, so that a script always ends)
        self.exit_when_stuck = False
        self.logger = node_logger(self.fqn)
        self._explicit_overrides = dict(parameter_overrides or {})
        overrides = self._ros_args.parameter_overrides(self.fqn)
        overrides.update(self._explicit_overrides)
        self.parameters = ParameterStore(self.fqn, overrides)
        sim = self.parameters.declare(
            "use_sim_time", False if use_sim_time is None else use_sim_time
        )
        self._use_sim_time = bool(sim)
        self._clock: Clock | None = None
        self._declarations: list[_Declaration] = []
        self._supervisor = Supervisor(self)
        #: parameter services, /parameter_events, /rosout and logger-level services
        self.builtin_services = BuiltinServices(self._supervisor, parameter_services)
        self._host_task: asyncio.Task[None] | None = None
        self._stop_event: anyio.Event | None = None
        self._failure: BaseException | None = None
        self._stop_duplicate_warnings: Callable[[], None] = lambda: None
        for kind, arguments, method in declared_methods(self):  # a node class's decorated methods
            self._declare(kind, arguments)(method)

    # -- identity ----------------------------------------------------------------------------

    @property
    def name(self) -> str:
        """The node's name."""
        return self._name

    @property
    def namespace(self) -> str:
        """The node's namespace (``/`` at the root)."""
        return self._namespace

    @property
    def fqn(self) -> str:
        """The fully qualified name, ``/namespace/name``."""
        return names.fully_qualified_node_name(self._name, self._namespace)

    @property
    def context(self) -> Context:
        """The context the node is bound to (only while it runs)."""
        if self._context is None:
            error = NotStartedError if self._supervisor.state == "new" else ClosedError
            raise error(self._supervisor.not_running_message())
        return self._context

    @property
    def requested_context(self) -> Context | None:
        """The context the node will bind to when it starts (None: the default context)."""
        return self._requested_context

    def bind(self, context: Context) -> None:
        """Run on ``context`` when the node starts (instead of the one given before, or the
        default context). Only before the node starts."""
        if self._supervisor.state != "new":
            raise AioroboError(f"node {self.fqn} already started; it cannot change context")
        self._requested_context = context

    @property
    def clock(self) -> Clock:
        """The node's ROS clock: the context's clock, or sim time from ``/clock``."""
        if self._clock is not None:
            return self._clock
        return self.context.clock

    @property
    def graph(self) -> Graph:
        """What the node can see of the graph (nodes, topics, endpoints, changes)."""
        return Graph(self.context.transport.graph, self.resolve_topic_name)

    @property
    def running(self) -> bool:
        """True between start and close."""
        return self._supervisor.state == "running"

    def resolve_topic_name(self, topic: str) -> str:
        """Expand and remap a topic or service name as this node sees it."""
        return names.resolve_name(topic, self._name, self._namespace, self._ros_args.remaps)

    def apply_args(self, args: Sequence[str] | RosArgs) -> None:
        """Apply ROS command-line arguments (before the node starts): remaps,
        ``__node``/``__ns``, and parameter overrides (which also update parameters already
        declared). ``args`` is a list such as ``["--ros-args", "-r", "a:=b"]`` or parsed
        arguments; :func:`aiorobo.run` applies its command line this way."""
        ros_args = args if isinstance(args, RosArgs) else parse_ros_args(list(args))
        if self._supervisor.state != "new":
            raise AioroboError(f"node {self.fqn} already started; arguments come too late")
        old = self._ros_args
        combined = dataclasses.replace(
            old,
            remaps=old.remaps + ros_args.remaps,
            parameters=old.parameters + ros_args.parameters,
            params_files=old.params_files + ros_args.params_files,
        )
        self._ros_args = combined
        self._name, self._namespace = combined.resolve_node(self._base_name, self._base_namespace)
        self.logger = node_logger(self.fqn)
        overrides = combined.parameter_overrides(self.fqn)
        overrides.update(self._explicit_overrides)
        for name, value in overrides.items():
            if self.parameters.has(name):
                self.set_parameter(name, value)
            else:
                self.parameters.add_override(name, value)
        if self.parameters.has("use_sim_time"):
            self._use_sim_time = bool(self.parameters.get("use_sim_time"))

    # -- declarative API ---------------------------------------------------------------------

    def publisher(
        self, msg_type: type[M], topic: str, *, qos: QoS | int | None = None
    ) -> Callable[[F], F]:
        """Decorate an async generator (each yielded message is published) or an
        ``async def f(publisher)``. Returns the function unchanged."""
        return self._declare("publisher", (msg_type, topic, qos))

    def subscription(
        self, msg_type: type[M], topic: str, *, qos: QoS | int | None = None
    ) -> Callable[[F], F]:
        """Decorate ``async def f(messages)``; ``messages`` is the :class:`Subscription`."""
        return self._declare("subscription", (msg_type, topic, qos))

    def service(
        self,
        srv_type: type[S],
        name: str,
        *,
        qos: QoS | int | None = None,
        concurrency: int = DEFAULT_CONCURRENCY,
    ) -> Callable[[F], F]:
        """Decorate ``async def handler(request) -> Response`` to serve ``name`` once the node
        runs (see :meth:`create_service`). Returns the function unchanged."""
        return self._declare("service", (srv_type, name, qos, concurrency))

    def action(self, action_type: Any, name: str, **options: Any) -> Callable[[F], F]:
        """Decorate an async generator ``execute(goal)`` (yields Feedback, then one Result) to
        serve the action ``name`` (options as for :meth:`create_action_server`)."""
        return self._declare("action", (action_type, name, options))

    def timer(self, period: float) -> Callable[[F], F]:
        """Decorate a function called every ``period`` seconds on the node's clock."""
        return self._declare("timer", (period,))

    def task(self) -> Callable[[F], F]:
        """Decorate ``async def f()`` to run as one of the node's handler tasks."""
        return self._declare("task", ())

    def _declare(self, kind: str, args: tuple[Any, ...]) -> Callable[[F], F]:
        def decorator(fn: F) -> F:
            check_handler(kind, fn)
            declaration = _Declaration(kind, fn, args)
            self._declarations.append(declaration)
            if self.running:
                self._realize(declaration)()
            return fn

        return decorator

    def _realize(self, d: _Declaration) -> Callable[[], None]:
        """Create the endpoint of a declaration; return what starts its handler."""
        spawn = self._supervisor.spawn
        if d.kind == "publisher":
            msg_type, topic, qos = d.args
            pub = self.create_publisher(msg_type, topic, qos=qos)
            return lambda: spawn(lambda: _publish_from(d.fn, pub), d.name)
        if d.kind == "subscription":
            msg_type, topic, qos = d.args
            sub = self.create_subscription(msg_type, topic, qos=qos)
            return lambda: spawn(lambda: _consume_with(d.fn, sub), d.name)
        if d.kind == "timer":
            timer = self._new_timer(d.args[0], d.fn, d.name)
            return lambda: spawn(timer.run, d.name)
        if d.kind == "service":
            srv_type, name, qos, concurrency = d.args
            self.create_service(srv_type, name, d.fn, qos=qos, concurrency=concurrency)
            return lambda: None
        if d.kind == "action":
            action_type, name, options = d.args
            self.create_action_server(action_type, name, d.fn, **options)
            return lambda: None
        return lambda: spawn(d.fn, d.name)

    # -- imperative API ----------------------------------------------------------------------

    def create_publisher(
        self, msg_type: type[M], topic: str, qos: QoS | int | None = None
    ) -> Publisher[M]:
        """A publisher of ``msg_type`` on ``topic`` (an int QoS is a KEEP_LAST depth)."""
        msg_type = as_message_type(msg_type, f"a publisher on {topic!r}")
        return self._supervisor.create_publisher(msg_type, topic, qos, cls=self.publisher_class)

    def create_subscription(
        self, msg_type: type[M], topic: str, qos: QoS | int | None = None
    ) -> Subscription[M]:
        """A subscription to ``topic``: an async iterator of ``msg_type`` messages."""
        msg_type = as_message_type(msg_type, f"a subscription to {topic!r}")
        return self._supervisor.create_subscription(msg_type, topic, qos)

    def create_generic_subscription(
        self, topic: str, type_name: str | None = None, qos: QoS | int | None = None
    ) -> GenericSubscription:
        """A subscription yielding raw CDR bytes and the type name, for any type."""
        return self._supervisor.create_generic_subscription(topic, type_name, qos)

    def create_service(
        self,
        srv_type: type[S],
        name: str,
        handler: ServiceHandler,
        *,
        qos: QoS | int | None = None,
        concurrency: int = DEFAULT_CONCURRENCY,
    ) -> ServiceServer[S]:
        """Serve ``name`` with ``handler(request) -> Response`` (async, or sync run on the loop).

        At most ``concurrency`` requests (default 16) are handled at once; up to the QoS depth
        (default 10) more wait in a queue, and beyond that callers get ServiceUnavailable
        ("busy"). A handler that raises sends the caller a ServiceError; the server goes on.
        """
        return self._supervisor.create_service(
            srv_type, name, handler, qos=qos, concurrency=concurrency
        )

    def create_client(
        self,
        srv_type: type[S],
        name: str,
        *,
        qos: QoS | int | None = None,
        reply_timeout: float | None = None,
    ) -> Client[S]:
        """A client of ``name``: ``await client.call(request, timeout=...)``.

        ``reply_timeout``: how long the transport waits for a reply before it gives up (None:
        the transport's default; ``math.inf``: as long as it takes, as an action's
        ``get_result`` does).
        """
        return self._supervisor.create_client(srv_type, name, qos=qos, reply_timeout=reply_timeout)

    def create_action_server(
        self, action_type: Any, name: str, execute: Callable[..., Any], **options: Any
    ) -> ActionServer:
        """Serve an action: ``accept=``, ``cancel=``, ``policy=`` (a ``GoalPolicy`` or
        ``"parallel"``, ``"queue"``, ``"reject_while_busy"``, ``"preempt"``),
        ``result_timeout=``, ``cancel_grace=``."""
        from aiorobo.actions._server import ActionServer

        return self._supervisor.make(
            ActionServer, lambda: (action_type, name, execute), owned=False, **options
        )

    def create_action_client(self, action_type: type[A], name: str) -> ActionClient[A]:
        """A client of an action: ``async with client.send_goal(goal) as handle: ...``."""
        from aiorobo.actions._client import ActionClient

        client: ActionClient[A] = self._supervisor.make(
            ActionClient, lambda: (action_type, name), owned=False
        )
        return client

    def remote_parameters(self, node_name: str) -> RemoteParameters:
        """The parameters of another node (``"/robot1/talker"``) through its parameter
        services: ``await remote.get("x")``, ``set``, ``list``, ``describe``."""
        from aiorobo.params._services import RemoteParameters

        return RemoteParameters(self, node_name)

    def create_timer(self, period: float, callback: Callable[[], Any]) -> Timer:
        """Call ``callback`` (sync or async) every ``period`` seconds on the node's clock."""
        if self._supervisor.state != "new":
            self._supervisor.require_running()
        timer = self._new_timer(period, callback, getattr(callback, "__qualname__", "timer"))
        self._supervisor.when_running(lambda: self._supervisor.spawn(timer.run, timer.name))
        return timer

    def _new_timer(self, period: float, callback: Callable[[], Any], name: str) -> Timer:
        timer = Timer(self, period, callback, name)
        self._supervisor.on_close(timer.cancel)
        return timer

    def activity_gate(self) -> anyio.Event | None:
        """What timers and ``@node.publisher`` generators wait for before each run.

        None (a plain node): they always run. A managed node
        (:class:`aiorobo.lifecycle.LifecycleNode`) returns an event that is set only while it
        is Active, so that its periodic work pauses in every other state.
        """
        return None

    def rate(self, hz: float) -> Rate:
        """An async iterator ticking ``0, 1, 2, ...`` at ``hz`` on the node's clock."""
        return Rate(self.clock, hz)

    async def sleep(self, seconds: float) -> None:
        """Sleep on the node's clock (sim time when ``use_sim_time`` is set)."""
        await self.clock.sleep(seconds)

    # -- parameters --------------------------------------------------------------------------

    def declare_parameter(self, name: str, default: Any = None, **descriptor: Any) -> Any:
        """Declare a parameter and return its value (an override wins over ``default``).

        Keywords: ``description``, ``read_only``, ``range`` (``(lo, hi)`` or an
        ``IntegerRange``/``FloatingPointRange``), ``type``, ``dynamic_typing``,
        ``additional_constraints``.
        """
        return self.parameters.declare(name, default, **descriptor)

    def get_parameter(self, name: str) -> Any:
        """A declared parameter's value."""
        return self.parameters.get(name)

    def set_parameter(self, name: str, value: Any) -> None:
        """Set a parameter; raises ParameterError with the reason when it is rejected."""
        result = self.parameters.set(name, value)
        if not result.successful:
            reason = result.reason
            if not reason.startswith(f"parameter {name!r}"):
                reason = f"cannot set parameter {name!r}: {reason}"
            raise ParameterError(reason)

    # -- lifecycle ---------------------------------------------------------------------------

    async def __aenter__(self) -> Node:
        if self._supervisor.state != "new":
            raise AioroboError(f"node {self.fqn} was already started; a node runs once")
        context = self._requested_context or default_context()
        await context.attach(self)
        self._context = context
        await self._supervisor.open(context)
        context.transport.add_node(self._node_info(), id(self))
        try:
            if self._use_sim_time:
                self._start_sim_time()
            self._stop_duplicate_warnings = self.graph.add_listener(DuplicateWarnings(self).check)
            self.builtin_services.start(self.parameters)
            self._supervisor.build_declared()  # endpoints created before the node started
            starters = [self._realize(d) for d in self._declarations]
        except BaseException as exc:
            await self._shutdown(type(exc), exc, exc.__traceback__)
            raise
        for start in starters:
            start()
        return self

    async def __aexit__(self, exc_type: Any, exc: Any, tb: Any) -> bool | None:
        return await self._shutdown(exc_type, exc, tb)

    async def _shutdown(self, exc_type: Any, exc: Any, tb: Any) -> bool | None:
        supervisor = self._supervisor
        if not supervisor.has_tasks:
            return None
        released = supervisor.state == "closed"  # closed from outside the block already
        if not released:
            supervisor.state = "closing"
        try:
            await supervisor.close(exc_type, exc, tb)
        finally:
            if not released:
                await self._release()
        return None

    async def _release(self) -> None:
        """Withdraw every endpoint, leave the graph and the context."""
        self._stop_duplicate_warnings()
        self._supervisor.release()
        if self._context is not None:
            self._context.transport.remove_node(self._node_info(), id(self))
        self._supervisor.state = "closed"
        if self._context is not None:
            await self._context.detach(self)

    def _node_info(self) -> NodeInfo:
        return NodeInfo(self._name, self._namespace)

    async def start(self) -> Node:
        """Start the node in the background (asyncio only: for notebooks and REPLs).

        ``node = await Node("nb").start()`` ... ``await node.aclose()``. On trio, use
        ``async with node:``.
        """
        if sniffio.current_async_library() != "asyncio":
            raise AioroboError("Node.start() works on asyncio only; on trio use `async with node:`")
        started = anyio.Event()
        self._stop_event = anyio.Event()
        stop = self._stop_event

        async def host() -> None:
            try:
                async with self:
                    started.set()
                    await stop.wait()
            except BaseException as exc:
                self._failure = exc
                started.set()
                if not isinstance(exc, (asyncio.CancelledError, Exception)):
                    raise
                self.logger.error("node %s stopped: %r", self.fqn, exc)

        self._host_task = asyncio.get_running_loop().create_task(host(), name=f"node {self.fqn}")
        await started.wait()
        if self._failure is not None:
            raise self._failure
        return self

    async def aclose(self) -> None:
        """Close the node: cancel its handlers, withdraw its endpoints, leave the context."""
        if self._host_task is not None:
            assert self._stop_event is not None
            self._stop_event.set()
            task, self._host_task = self._host_task, None
            await asyncio.shield(task) if not task.done() else None
            return
        if self.running and self._supervisor.has_tasks:
            # closed from outside its `async with` block: cancel the handlers and withdraw
            # everything now; the block's exit waits for the handlers
            self._supervisor.cancel_handlers()
            await self._release()

    def _start_sim_time(self) -> None:
        """Follow ``/clock``: the node's clock becomes a ManualClock set by each message."""
        from aiorobo._msgs.rosgraph_msgs.msg import Clock as ClockMsg

        clock = ManualClock(0)
        self._clock = clock
        sub = self.create_subscription(ClockMsg, "/clock", qos=QoS.clock())

        async def follow() -> None:
            async for msg in sub:
                clock.set_ns(msg.clock.sec * NS + msg.clock.nanosec, allow_backwards=True)

        self._supervisor.spawn(follow, "use_sim_time /clock")

    def __repr__(self) -> str:
        return f"<Node {self.fqn} {self._supervisor.state}>"


async def _publish_from(fn: Callable[..., Any], pub: Publisher[Any]) -> None:
    try:
        if inspect.isasyncgenfunction(fn):
            params = inspect.signature(fn).parameters
            gen: AsyncIterator[Any] = fn(pub) if params else fn()
            node = pub.node
            gated = node.activity_gate() is not None  # a managed node: pause while not Active
            if gated:
                await wait_for_activity(node)
            async for msg in gen:
                await pub.publish(msg)
                if gated:
                    await wait_for_activity(node)
        else:
            await fn(pub)
    except Exception as exc:
        pub.fail(exc)
        raise


async def _consume_with(fn: Callable[..., Any], sub: Subscription[Any]) -> None:
    try:
        await fn(sub)
    except Exception as exc:
        sub.fail(exc)
        raise
