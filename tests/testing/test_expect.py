"""Expectations on topics and clients: they pass on what the requirement says, and a failure
says what was seen instead."""

from __future__ import annotations

from typing import Any

import anyio
import pytest

from aiorobo import Context, Node, ServiceUnavailable
from aiorobo.testing import VirtualClock, expect
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.geometry_msgs.msg import Twist

pytestmark = pytest.mark.anyio


def _twist(x: float) -> Twist:
    msg = Twist()
    msg.linear.x = x
    return msg


async def test_message_matching_a_predicate_within_virtual_time() -> None:
    clock = VirtualClock()
    async with Context(clock=clock) as ctx, Node("controller", context=ctx) as node:
        pub = node.create_publisher(Twist, "/cmd_vel")
        async with expect(node, "/cmd_vel") as cmd_vel:
            for x in (1.0, 0.5, 0.0):
                await pub.publish(_twist(x))
            stopped = await cmd_vel.message(lambda m: m.linear.x == 0.0, within=0.5)
            assert stopped.linear.x == 0.0 and cmd_vel.count == 3


async def test_failure_says_what_was_seen_and_who_publishes() -> None:
    clock = VirtualClock()
    async with Context(clock=clock) as ctx, Node("controller", context=ctx) as node:
        pub = node.create_publisher(Twist, "/cmd_vel")
        async with expect(node, "/cmd_vel") as cmd_vel, anyio.create_task_group() as tg:
            await pub.publish(_twist(1.0))

            async def time_passes() -> None:
                await clock.advance(1.0)

            tg.start_soon(time_passes)
            with pytest.raises(AssertionError) as failure:
                await cmd_vel.message(lambda m: m.linear.x == 0.0, within=0.5)
    text = str(failure.value)
    assert "no message on /cmd_vel matching <lambda> within 0.5 s" in text
    assert "saw 1 message(s)" in text and "x=1.0" in text
    assert "publishers: /controller" in text


async def test_no_message_for_a_while() -> None:
    clock = VirtualClock()
    async with Context(clock=clock) as ctx, Node("quiet", context=ctx) as node:
        pub = node.create_publisher(Twist, "/cmd_vel")
        async with anyio.create_task_group() as tg:
            quiet = expect(node, "/cmd_vel")
            tg.start_soon(clock.advance, 2.0)
            await quiet.no_message(for_=1.0)
        loud = expect(node, "/cmd_vel")
        await pub.publish(_twist(2.0))
        async with anyio.create_task_group() as tg:
            tg.start_soon(clock.advance, 2.0)
            with pytest.raises(AssertionError, match=r"expected no message on /cmd_vel for 1 s"):
                await loud.no_message(for_=1.0)


async def test_client_fails_with_the_expected_error() -> None:
    async with Context() as ctx, Node("caller", context=ctx) as node:
        client = node.create_client(AddTwoInts, "/nobody")
        error = await expect(client).to_fail_with(ServiceUnavailable, timeout=0.05)
        assert "no server" in str(error)

        async def add(request: Any) -> Any:
            return AddTwoInts.Response(sum=request.a + request.b)

        node.create_service(AddTwoInts, "/adder", add)
        answering = node.create_client(AddTwoInts, "/adder")
        with pytest.raises(AssertionError, match="expected ServiceUnavailable, but it answered"):
            await expect(answering).to_fail_with(ServiceUnavailable)
