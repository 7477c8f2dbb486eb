"""Expectations that read like the requirement they check.

::

    await expect(node, "/cmd_vel").message(lambda m: m.linear.x == 0, within=0.5)
    await expect(node, "/cmd_vel").no_message(for_=1.0)
    await expect(client).to_fail_with(ServiceUnavailable)

Times are seconds on the node's clock, so under a :class:`~aiorobo.testing.VirtualClock` they
are virtual seconds (whoever drives the clock, a replay or the test itself, makes them pass), and
a wall-clock bound (``wall_timeout``) keeps a test from hanging when nothing drives it. A failure
is an ``AssertionError`` that says what was seen instead: the last messages and the publishers.

A topic expectation listens from the moment it is created. To be sure not to miss a message that
the code under test sends at once, create it first and await it later, or use it as a context
manager::

    async with expect(node, "/cmd_vel") as cmd_vel:
        await trigger()
        await cmd_vel.message(lambda m: m.linear.x == 0, within=0.5)
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import anyio

from aiorobo._registry import get_interface
from aiorobo.codec import deserialize

if TYPE_CHECKING:
    from aiorobo._node import Node
    from aiorobo._service import Client
    from aiorobo._subscription import GenericSubscription

__all__ = ["ClientExpectation", "TopicExpectation", "expect"]

#: how long any expectation may take in wall-clock seconds before it fails anyway
WALL_TIMEOUT = 30.0
#: how many of the messages seen a failure message shows
SHOWN = 5


def expect(target: Any, topic: str | None = None) -> Any:
    """``expect(node, "/topic")``: a :class:`TopicExpectation`; ``expect(client)``: a
    :class:`ClientExpectation`."""
    if topic is not None:
        return TopicExpectation(target, topic)
    if hasattr(target, "call") and hasattr(target, "service_name"):
        return ClientExpectation(target)
    raise TypeError("expect() takes (node, topic) or a service client")


def _describe(predicate: Callable[[Any], object] | None) -> str:
    if predicate is None:
        return ""
    name = getattr(predicate, "__name__", repr(predicate))
    return f" matching {name}"


class TopicExpectation:
    """What is expected of the messages on one topic, seen by ``node`` from now on."""

    def __init__(self, node: Node, topic: str, *, wall_timeout: float = WALL_TIMEOUT) -> None:
        self.node = node
        self.topic = node.resolve_topic_name(topic)
        self.wall_timeout = wall_timeout
        self._sub: GenericSubscription = node.create_generic_subscription(self.topic, qos=100)
        self.seen: deque[Any] = deque(maxlen=SHOWN)
        self.count = 0
        self._managed = False  # inside `async with`: it stays open for several checks

    async def __aenter__(self) -> TopicExpectation:
        self._managed = True
        return self

    async def __aexit__(self, *exc_info: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop listening."""
        self._sub.close()

    def _done(self) -> None:
        if not self._managed:
            self.close()

    async def _next(self) -> Any:
        raw = await self._sub.receive()
        message = deserialize(raw.data, get_interface(raw.type_name))
        self.seen.append(message)
        self.count += 1
        return message

    def _report(self, what: str) -> str:
        publishers = ", ".join(sorted({p.node_fqn for p in self.node.graph.publishers(self.topic)}))
        if not self.seen:
            saw = "no message at all"
        else:
            shown = "; ".join(repr(m) for m in self.seen)
            saw = f"{self.count} message(s), the last: {shown}"
        return f"{what}; saw {saw}; publishers: {publishers or 'none'}"

    async def message(
        self,
        predicate: Callable[[Any], object] | None = None,
        *,
        within: float = 1.0,
    ) -> Any:
        """The first message (``predicate(msg)`` true, if given) within ``within`` seconds of
        the node's clock; AssertionError saying what came instead."""
        found: list[Any] = []
        clock = self.node.clock

        async def wait() -> None:
            while True:
                msg = await self._next()
                if predicate is None or predicate(msg):
                    found.append(msg)
                    return

        async with anyio.create_task_group() as tg:

            async def deadline() -> None:
                await clock.sleep(within)
                tg.cancel_scope.cancel()

            async def first() -> None:
                await wait()
                tg.cancel_scope.cancel()

            tg.start_soon(deadline)
            tg.start_soon(first)
            with anyio.move_on_after(self.wall_timeout) as wall:
                await anyio.sleep_forever()
            if wall.cancelled_caught:
                tg.cancel_scope.cancel()
        if not found:
            self._done()
            what = f"no message on {self.topic}{_describe(predicate)} within {within:g} s"
            raise AssertionError(self._report(what))
        self._done()
        return found[0]

    async def no_message(
        self, predicate: Callable[[Any], object] | None = None, *, for_: float = 1.0
    ) -> None:
        """No message (matching ``predicate``, if given) for ``for_`` seconds of the node's
        clock; AssertionError naming the one that came."""
        unexpected: list[Any] = []
        with anyio.move_on_after(self.wall_timeout):
            async with anyio.create_task_group() as tg:

                async def watch() -> None:
                    while True:
                        msg = await self._next()
                        if predicate is None or predicate(msg):
                            unexpected.append(msg)
                            tg.cancel_scope.cancel()
                            return

                tg.start_soon(watch)
                await self.node.clock.sleep(for_)
                tg.cancel_scope.cancel()
        self._done()
        if unexpected:
            what = (
                f"expected no message on {self.topic}{_describe(predicate)} for {for_:g} s, "
                f"got {unexpected[0]!r}"
            )
            raise AssertionError(self._report(what))


class ClientExpectation:
    """What is expected of calls through a service client."""

    def __init__(self, client: Client[Any], *, timeout: float = 1.0) -> None:
        self.client = client
        self.timeout = timeout

    async def to_fail_with(
        self, error: type[BaseException], request: Any = None, *, timeout: float | None = None
    ) -> BaseException:
        """Call the service (``request`` or a default request) and return the error it raised,
        which must be an ``error``; AssertionError when it answered or failed otherwise."""
        if request is None:
            request = self.client.request_type()
        limit = self.timeout if timeout is None else timeout
        try:
            response = await self.client.call(request, timeout=limit)
        except error as raised:
            return raised
        except Exception as other:
            raise AssertionError(
                f"{self.client.service_name}: expected {error.__name__}, got "
                f"{type(other).__name__}: {other}"
            ) from other
        raise AssertionError(
            f"{self.client.service_name}: expected {error.__name__}, but it answered {response!r}"
        )
