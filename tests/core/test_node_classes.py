"""The rclpy habit: a ``class Talker(Node)`` that creates its endpoints in ``__init__``,
before the node runs, and methods decorated with aiorobo's module-level decorators."""

from __future__ import annotations

from typing import Any

import anyio
import pytest

import aiorobo
from aiorobo import ClosedError, Context, Node, NotStartedError
from interfaces.example_interfaces.srv import AddTwoInts
from tests.core._msgs import Text

pytestmark = pytest.mark.anyio


class Talker(Node):
    """Creates a publisher, a subscription, a timer, a service and a client in __init__."""

    def __init__(self, **options: Any) -> None:
        super().__init__("talker", **options)
        self.pub = self.create_publisher(Text, "chatter", 10)
        self.echo = self.create_subscription(Text, "chatter", 10)
        self.ticks = 0
        self.timer = self.create_timer(0.1, self.tick)  # type: ignore[assignment, method-assign]
        self.server = self.create_service(AddTwoInts, "add_two_ints", self.add)
        self.client = self.create_client(AddTwoInts, "add_two_ints")

    def tick(self) -> None:
        self.ticks += 1

    async def add(self, request: Any) -> Any:
        return AddTwoInts.Response(sum=request.a + request.b)


class Decorated(Node):
    """Methods declared with aiorobo.publisher / subscription / service / timer."""

    def __init__(self, **options: Any) -> None:
        super().__init__("decorated", **options)
        self.heard: list[str] = []
        self.got = anyio.Event()

    @aiorobo.publisher(Text, "words")
    async def words(self):  # type: ignore[no-untyped-def]
        for word in ("a", "b"):
            yield Text(data=word)

    @aiorobo.subscription(Text, "words")
    async def listen(self, messages: Any) -> None:
        async for msg in messages:
            self.heard.append(msg.data)
            if len(self.heard) == 2:
                self.got.set()

    @aiorobo.service(AddTwoInts, "double")
    async def double(self, request: Any) -> Any:
        return AddTwoInts.Response(sum=2 * request.a)


async def test_endpoints_created_in_init_come_up_when_the_node_starts() -> None:
    from aiorobo.testing import VirtualClock

    clock = VirtualClock()
    node = Talker()
    with pytest.raises(NotStartedError, match="created before node /talker started"):
        await node.pub.publish(Text(data="too early"))
    with pytest.raises(NotStartedError, match="has not started"):
        _ = node.context
    async with Context(clock=clock) as ctx:
        node = Talker(context=ctx)
        async with node:
            assert node.pub.subscription_count == 1  # matched before any handler ran
            await node.pub.publish(Text(data="hi"))
            assert (await node.echo.receive()).data == "hi"
            response = await node.client.call(AddTwoInts.Request(a=2, b=3), timeout=5)
            assert response.sum == 5
            await clock.advance(0.35)
            assert node.ticks == 3
    with pytest.raises(ClosedError, match="is closed"):
        node.create_publisher(Text, "late")


async def test_decorated_methods_of_a_node_class() -> None:
    async with Context() as ctx, Decorated(context=ctx) as node:
        with anyio.fail_after(10):
            await node.got.wait()  # type: ignore[attr-defined]
        client = node.create_client(AddTwoInts, "double")
        assert (await client.call(AddTwoInts.Request(a=4), timeout=5)).sum == 8
    assert node.heard == ["a", "b"]  # type: ignore[attr-defined]


def test_decorated_method_shapes_are_checked_at_class_definition() -> None:
    with pytest.raises(TypeError, match=r"@node.subscription on .*listen: it must take one"):

        class Wrong(Node):
            @aiorobo.subscription(Text, "words")
            async def listen(self) -> None:
                return None


async def test_remaps_apply_to_endpoints_created_in_init() -> None:
    async with Context() as ctx:
        node = Talker(context=ctx, args=["--ros-args", "-r", "chatter:=renamed"])
        async with node:
            assert node.pub.topic == node.echo.topic == "/renamed"
