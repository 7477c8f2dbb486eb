"""The main demo: a talker, a listener, a service and an action on the in-memory transport.

It prints what happens and ends by itself (``aiorobo demo``).
"""

from __future__ import annotations

from collections.abc import Callable

import anyio

from aiorobo._context import Context
from aiorobo._node import Node

__all__ = ["run_demo"]


async def run_demo(
    count: int = 5, rate_hz: float = 10.0, echo: Callable[[str], None] = print
) -> None:
    """Run the demo nodes until the listener has heard ``count`` messages."""
    from interfaces.std_msgs.msg import String

    async with Context(transport="memory") as ctx:
        talker = Node("talker", namespace="/demo", context=ctx)
        listener = Node("listener", namespace="/demo", context=ctx)
        heard = anyio.Event()

        @talker.publisher(String, "chatter", qos=10)
        async def chatter():  # type: ignore[no-untyped-def]
            async for n in talker.rate(rate_hz):
                msg = String(data=f"Hello {n}")
                echo(f"[talker]   publishing: {msg.data!r}")
                yield msg

        @listener.subscription(String, "chatter")
        async def listen(messages):  # type: ignore[no-untyped-def]
            received = 0
            async for msg in messages:
                received += 1
                echo(f"[listener] heard:      {msg.data!r}")
                if received == count:
                    heard.set()

        async with listener, talker:
            with anyio.fail_after(30):
                await heard.wait()
        echo(f"[demo]     done: {count} messages over /demo/chatter")
