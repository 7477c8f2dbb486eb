"""Handler mistakes fail when they are declared, with a TypeError naming the function and
what is expected; failing timers and handlers apply the node's policy and say so."""

from __future__ import annotations

import logging
from typing import Any

import pytest

from aiorobo import Context, Node
from aiorobo.testing import VirtualClock
from tests.core._msgs import Text as String

pytestmark = pytest.mark.anyio


def test_publisher_that_neither_yields_nor_takes_the_publisher() -> None:
    node = Node("checks")

    async def produce() -> None:
        return None

    with pytest.raises(TypeError, match=r"@node.publisher on .*produce: .*publisher argument"):
        node.publisher(String, "chatter")(produce)


def test_subscription_without_an_argument() -> None:
    node = Node("checks")

    async def listen() -> None:
        return None

    with pytest.raises(TypeError, match=r"@node.subscription on .*listen: it must take one"):
        node.subscription(String, "chatter")(listen)


def test_action_execute_that_is_not_an_async_generator() -> None:
    from interfaces.action_tutorials_interfaces.action import Fibonacci

    node = Node("checks")

    async def execute(goal: Any) -> Any:
        return Fibonacci.Result()

    with pytest.raises(TypeError, match=r"@node.action on .*execute: not an async generator"):
        node.action(Fibonacci, "fibonacci")(execute)


def test_sync_function_as_subscription_and_timer_taking_arguments() -> None:
    node = Node("checks")

    def listen(messages: Any) -> None:
        return None

    def tick(n: int) -> None:
        return None

    with pytest.raises(TypeError, match="not an async function"):
        node.subscription(String, "chatter")(listen)
    with pytest.raises(TypeError, match="it must take no argument"):
        node.timer(1.0)(tick)


def test_well_formed_handlers_are_accepted() -> None:
    node = Node("checks")

    async def gen():  # type: ignore[no-untyped-def]
        yield String(data="x")

    async def with_pub(pub: Any) -> None:
        return None

    async def listen(messages: Any, *, extra: int = 0) -> None:
        return None

    assert node.publisher(String, "a")(gen) is gen
    assert node.publisher(String, "b")(with_pub) is with_pub
    assert node.subscription(String, "c")(listen) is listen


async def test_a_failing_timer_is_logged_and_keeps_running(
    caplog: pytest.LogCaptureFixture,
) -> None:
    clock = VirtualClock()
    calls: list[int] = []
    async with Context(clock=clock) as ctx, Node("ticker", context=ctx) as node:

        def tick() -> None:
            calls.append(len(calls))
            if len(calls) == 2:
                raise RuntimeError("second tick fails")

        with caplog.at_level(logging.ERROR):
            timer = node.create_timer(0.1, tick)
            await clock.advance(0.55)
    assert calls == [0, 1, 2, 3, 4]
    assert timer.failures == 1
    assert "second tick fails" in caplog.text and "timer" in caplog.text
