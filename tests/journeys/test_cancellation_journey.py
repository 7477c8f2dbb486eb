"""Cancellation stays responsive with a full queue: ``async for msg in sub`` stops at the next
message, not after draining 1000 queued ones, on asyncio and on trio."""

from __future__ import annotations

import time

import anyio
import pytest

from aiorobo import Context, Node, QoS
from aiorobo.qos import History
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio
QUEUED = 1000


async def _filled(node: Node) -> tuple[object, object]:
    sub = node.create_subscription(String, "load", qos=QoS(depth=QUEUED, history=History.KEEP_ALL))
    pub = node.create_publisher(String, "load", qos=QoS(depth=QUEUED, history=History.KEEP_ALL))
    for n in range(QUEUED):
        pub.publish_nowait(String(data=str(n)))
    return sub, pub


async def test_loop_in_a_cancelled_scope_stops_at_the_first_message() -> None:
    """Before the fix it took all 1000 (no checkpoint until the queue ran dry)."""
    async with Context() as ctx, Node("reader", context=ctx) as node:
        sub, _ = await _filled(node)
        taken = 0
        with anyio.CancelScope() as scope:
            scope.cancel()
            async for _msg in sub:  # type: ignore[attr-defined]
                taken += 1
        assert taken == 0
        assert sub.statistics().queued == QUEUED  # type: ignore[attr-defined]


async def test_cancel_reaches_a_slow_handler_at_its_next_message() -> None:
    """A handler that works without awaiting (CPU or a blocking call) still gives the loop a
    checkpoint per message, so another task (a Ctrl-C handler) can cancel it at once."""
    async with Context() as ctx, Node("reader", context=ctx) as node:
        sub, _ = await _filled(node)
        taken = 0
        third = anyio.Event()
        async with anyio.create_task_group() as tg:

            async def read() -> None:
                nonlocal taken
                async for _msg in sub:  # type: ignore[attr-defined]
                    taken += 1
                    time.sleep(0.01)  # the slow, blocking work of the handler
                    if taken == 3:
                        third.set()

            async def interrupt() -> None:
                await third.wait()
                tg.cancel_scope.cancel()

            tg.start_soon(read)
            tg.start_soon(interrupt)
        assert 3 <= taken <= 5  # not the 1000 queued
