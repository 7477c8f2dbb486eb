"""A blocking facade for scripts and REPLs: aiorobo without ``async``.

::

    from aiorobo.blocking import open_node

    with open_node("client") as node:
        pub = node.create_publisher(String, "chatter")
        pub.publish(String(data="hi"))
        sub = node.create_subscription(String, "chatter")
        msg = sub.receive(timeout=1.0)                     # WaitTimeout if none came
        add = node.create_client(AddTwoInts, "add_two_ints")
        print(add.call(AddTwoInts.Request(a=2, b=3), timeout=1.0).sum)
        fib = node.create_action_client(Fibonacci, "fibonacci")
        result = fib.send_goal(Fibonacci.Goal(order=5), feedback=print, timeout=10.0)

Every node of the process runs on one event loop in a background thread (an anyio blocking
portal), so blocking nodes share the loop's default context and see each other. Each call
waits for its result in the caller's thread; Ctrl-C (KeyboardInterrupt) cancels the operation
it interrupts (a goal is canceled on the server) and propagates. Nodes close when their
``with`` block ends, on :meth:`BlockingNode.close`, or at interpreter exit (atexit), which also
stops the loop thread.
"""

from __future__ import annotations

import atexit
import threading
import time
from collections.abc import Awaitable, Callable, Iterator
from concurrent.futures import Future
from contextlib import AbstractContextManager, suppress
from typing import Any, Generic, TypeVar

import anyio
from anyio.from_thread import BlockingPortal, start_blocking_portal

from aiorobo._errors import AioroboError, ClosedError, WaitTimeout
from aiorobo._node import Node
from aiorobo._publisher import Publisher
from aiorobo._service import Client
from aiorobo._subscription import Subscription
from aiorobo.actions._client import ActionClient, ClientGoalHandle
from aiorobo.qos import QoS

__all__ = [
    "BlockingActionClient",
    "BlockingClient",
    "BlockingGoal",
    "BlockingNode",
    "BlockingPublisher",
    "BlockingSubscription",
    "open_node",
    "run",
    "shutdown",
]

M = TypeVar("M")
T = TypeVar("T")


class _Runtime:
    """The loop thread: one blocking portal and the nodes running on it."""

    def __init__(self, backend: str) -> None:
        self._cm: AbstractContextManager[BlockingPortal] = start_blocking_portal(backend)
        self.portal = self._cm.__enter__()
        self.nodes: list[BlockingNode] = []

    def run(self, fn: Callable[..., Awaitable[T]], *args: Any) -> T:
        """Run ``fn(*args)`` on the loop and wait; Ctrl-C cancels it there and propagates."""
        future: Future[T] = self.portal.start_task_soon(fn, *args)
        try:
            return future.result()
        except KeyboardInterrupt:
            future.cancel()
            raise

    def call(self, fn: Callable[..., T], *args: Any) -> T:
        """Run the plain function ``fn(*args)`` on the loop thread and return its value."""
        return self.portal.call(fn, *args)

    def close(self) -> None:
        for node in list(reversed(self.nodes)):
            node.close()
        self._cm.__exit__(None, None, None)


_RUNTIME: _Runtime | None = None
_LOCK = threading.Lock()


def _runtime(backend: str = "asyncio") -> _Runtime:
    global _RUNTIME
    with _LOCK:
        if _RUNTIME is None:
            _RUNTIME = _Runtime(backend)
            atexit.register(shutdown)
        return _RUNTIME


def run(fn: Callable[..., Awaitable[T]], *args: Any) -> T:
    """Run ``await fn(*args)`` on the loop thread of the blocking nodes and return its value
    (the escape hatch to any async API, e.g. ``run(context.aclose)``)."""
    return _runtime().run(fn, *args)


def shutdown() -> None:
    """Close every blocking node and stop the loop thread (also run at interpreter exit).
    The next :func:`open_node` starts a new loop."""
    global _RUNTIME
    with _LOCK:
        runtime, _RUNTIME = _RUNTIME, None
    if runtime is not None:
        runtime.close()


async def _within(timeout: float | None, what: Callable[[], str], fn: Callable[[], Any]) -> Any:
    try:
        with anyio.fail_after(timeout):
            return await fn()
    except TimeoutError:
        raise WaitTimeout(what()) from None


def _seconds(timeout: float | None) -> str:
    return f"{float(timeout)!r} s" if timeout is not None else "ever"


class BlockingNode:
    """A :class:`~aiorobo.Node` driven from synchronous code (see :func:`open_node`)."""

    def __init__(self, node: Node, runtime: _Runtime) -> None:
        self.node = node
        self._runtime = runtime
        self._cm = runtime.portal.wrap_async_context_manager(node)
        self._cm.__enter__()
        runtime.nodes.append(self)
        self._closed = False

    @property
    def name(self) -> str:
        """The node's fully qualified name."""
        return self.node.fqn

    def create_publisher(
        self, msg_type: type[M], topic: str, qos: QoS | int | None = None
    ) -> BlockingPublisher[M]:
        """A publisher of ``msg_type`` on ``topic``."""
        pub = self._runtime.call(self.node.create_publisher, msg_type, topic, qos)
        return BlockingPublisher(pub, self._runtime)

    def create_subscription(
        self, msg_type: type[M], topic: str, qos: QoS | int | None = None
    ) -> BlockingSubscription[M]:
        """A subscription; messages queue (up to its QoS depth) until taken."""
        sub = self._runtime.call(self.node.create_subscription, msg_type, topic, qos)
        return BlockingSubscription(sub, self._runtime)

    def create_client(self, srv_type: type[Any], name: str) -> BlockingClient:
        """A service client."""
        return BlockingClient(self._runtime.call(self.node.create_client, srv_type, name), self)

    def create_service(self, srv_type: type[Any], name: str, handler: Callable[..., Any]) -> Any:
        """Serve ``name``; ``handler(request) -> Response`` runs on the loop thread, so it
        must be quick (or be an ``async def``)."""
        return self._runtime.call(self.node.create_service, srv_type, name, handler)

    def create_action_server(
        self, action_type: Any, name: str, execute: Callable[..., Any], **options: Any
    ) -> Any:
        """Serve an action with an async generator ``execute`` (as Node.create_action_server)."""

        def create() -> Any:
            return self.node.create_action_server(action_type, name, execute, **options)

        return self._runtime.call(create)

    def create_action_client(self, action_type: Any, name: str) -> BlockingActionClient:
        """An action client."""
        client = self._runtime.call(self.node.create_action_client, action_type, name)
        return BlockingActionClient(client, self._runtime)

    def sleep(self, seconds: float) -> None:
        """Sleep on the node's clock."""
        self._runtime.run(self.node.sleep, seconds)

    def close(self) -> None:
        """Close the node (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self in self._runtime.nodes:
            self._runtime.nodes.remove(self)
        self._cm.__exit__(None, None, None)

    def __enter__(self) -> BlockingNode:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<BlockingNode {self.node.fqn} {'closed' if self._closed else 'running'}>"


def open_node(
    name: str, namespace: str = "", *, backend: str = "asyncio", **options: Any
) -> BlockingNode:
    """Start a node on the shared loop thread; use it as ``with open_node("n") as node:``.

    ``options`` are those of :class:`~aiorobo.Node` (``context=``, ``args=`` ...).
    """
    runtime = _runtime(backend)
    node = Node(name, namespace, **options)
    return BlockingNode(node, runtime)


class BlockingPublisher(Generic[M]):
    """Publishes from synchronous code."""

    def __init__(self, pub: Publisher[M], runtime: _Runtime) -> None:
        self.publisher = pub
        self._runtime = runtime

    @property
    def topic(self) -> str:
        """The fully qualified topic name."""
        return self.publisher.topic

    def publish(self, msg: M) -> None:
        """Publish ``msg`` (waits only under KEEP_ALL backpressure)."""
        self._runtime.run(self.publisher.publish, msg)

    def wait_for_subscribers(self, count: int = 1, timeout: float | None = None) -> bool:
        """Wait until ``count`` subscriptions are matched; False on timeout."""
        return self._runtime.run(self.publisher.wait_for_subscribers, count, timeout)


class BlockingSubscription(Generic[M]):
    """Takes messages from synchronous code."""

    def __init__(self, sub: Subscription[M], runtime: _Runtime) -> None:
        self.subscription = sub
        self._runtime = runtime

    @property
    def topic(self) -> str:
        """The fully qualified topic name."""
        return self.subscription.topic

    def receive(self, timeout: float | None = None) -> M:
        """The next message; :class:`~aiorobo.WaitTimeout` (a TimeoutError: "no message on
        /chatter within 1.0 s; publishers: 0") if none came within ``timeout`` seconds."""
        sub = self.subscription

        def what() -> str:
            return f"no message on {sub.topic} within {_seconds(timeout)}; " + (
                f"publishers: {sub.publisher_count}"
            )

        result: M = self._runtime.run(_within, timeout, what, sub.receive)
        return result

    def messages(self, count: int | None = None, timeout: float | None = None) -> Iterator[M]:
        """Iterate messages as they come: ``count`` of them (None: until the subscription
        closes), each within ``timeout`` seconds."""
        taken = 0
        while count is None or taken < count:
            try:
                yield self.receive(timeout)
            except ClosedError:
                return
            taken += 1

    def wait_for_publishers(self, count: int = 1, timeout: float | None = None) -> bool:
        """Wait until ``count`` publishers are matched; False on timeout."""
        return self._runtime.run(self.subscription.wait_for_publishers, count, timeout)

    def close(self) -> None:
        """Stop receiving."""
        self._runtime.call(self.subscription.close)


class BlockingClient:
    """Calls a service from synchronous code."""

    def __init__(self, client: Client[Any], node: BlockingNode) -> None:
        self.client = client
        self._runtime = node._runtime

    def wait_for_service(self, timeout: float | None = None) -> bool:
        """Wait until a server is there; False on timeout."""
        return self._runtime.run(self.client.wait_for_service, timeout)

    def call(self, request: Any, timeout: float | None = None) -> Any:
        """Send ``request``; the response, or ServiceTimeout / ServiceUnavailable /
        ServiceError as for :meth:`aiorobo.Client.call`."""
        return self._runtime.run(self.client.call, request, timeout)


class BlockingGoal:
    """An accepted goal followed from synchronous code."""

    def __init__(self, handle: ClientGoalHandle[Any, Any], runtime: _Runtime) -> None:
        self.handle = handle
        self._runtime = runtime

    @property
    def status(self) -> Any:
        """The goal's latest known :class:`~aiorobo.GoalState`."""
        return self.handle.status

    def feedback(self, timeout: float | None = None) -> Iterator[Any]:
        """Feedback messages until the goal ends, each within ``timeout`` seconds."""
        while (item := self._next_feedback(timeout)) is not _END:
            yield item

    def _next_feedback(self, timeout: float | None) -> Any:
        handle = self.handle

        async def next_feedback() -> Any:
            try:
                return await anext(handle)
            except StopAsyncIteration:
                return _END

        def what() -> str:
            return f"no feedback from the goal within {_seconds(timeout)}"

        return self._runtime.run(_within, timeout, what, next_feedback)

    def result(self, timeout: float | None = None) -> Any:
        """The Result; GoalAborted / GoalCanceled as for ``await handle.result()``."""
        return self._runtime.run(
            _within,
            timeout,
            lambda: f"the goal did not end within {_seconds(timeout)}",
            self.handle.result,
        )

    def cancel(self, timeout: float | None = None) -> Any:
        """Ask the server to cancel the goal; the ``CancelGoal.Response``."""
        return self._runtime.run(self.handle.cancel, timeout)


_END = object()


class BlockingActionClient:
    """Sends action goals from synchronous code."""

    def __init__(self, client: ActionClient[Any], runtime: _Runtime) -> None:
        self.client = client
        self._runtime = runtime

    def wait_for_server(self, timeout: float | None = None) -> bool:
        """Wait until the action server is there; False on timeout."""
        return self._runtime.run(self.client.wait_for_server, timeout)

    def send_goal_async(self, goal: Any, timeout: float | None = None) -> BlockingGoal:
        """Send ``goal`` and return its :class:`BlockingGoal` once accepted (GoalRejected)."""

        async def send() -> ClientGoalHandle[Any, Any]:
            handle: ClientGoalHandle[Any, Any] = await self.client.send_goal(goal, timeout=timeout)
            return handle

        return BlockingGoal(self._runtime.run(send), self._runtime)

    def send_goal(
        self,
        goal: Any,
        *,
        feedback: Callable[[Any], Any] | None = None,
        timeout: float | None = None,
    ) -> Any:
        """Send ``goal``, call ``feedback(msg)`` (in this thread) for each feedback message,
        and return the Result. Past ``timeout`` seconds, or on Ctrl-C, the goal is canceled
        and TimeoutError (or KeyboardInterrupt) raised."""
        deadline = None if timeout is None else time.monotonic() + timeout
        handle = self.send_goal_async(goal, timeout=timeout)
        try:
            while (message := handle._next_feedback(_left(deadline))) is not _END:
                if feedback is not None:
                    feedback(message)
            return handle.result(_left(deadline))
        except (TimeoutError, KeyboardInterrupt):
            if not handle.handle.done:
                with suppress(AioroboError):
                    handle.cancel(timeout=1.0)
            raise


def _left(deadline: float | None) -> float | None:
    return None if deadline is None else max(0.0, deadline - time.monotonic())
