"""Two routers meshed with ``aiorobo router --connect``: one graph across both, and traffic
that resumes by itself when the router in the middle restarts (loopback only)."""

from __future__ import annotations

import os
import subprocess
import sys
from typing import Any

import anyio
import pytest

from aiorobo import Context, Node, ServiceUnavailable
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String
from tests.zenoh.zenoh_helpers import free_port, start_peer, start_router, stop, zenoh_options

WAIT = 20.0


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


async def _next_message(sub: object) -> String:
    with anyio.fail_after(WAIT):
        return await sub.receive()  # type: ignore[attr-defined,no-any-return]


@pytest.mark.anyio
async def test_meshed_routers_span_one_graph_and_survive_a_restart() -> None:
    first, second = free_port(), free_port()
    middle = start_router(first)
    edge = start_router(second, "--connect", f"tcp/127.0.0.1:{first}")
    peers = []
    try:
        # talker and servers on the first router; listener, client and CLI on the second
        peers.append(start_peer("talker", f"tcp/127.0.0.1:{first}"))
        peers.append(start_peer("server", f"tcp/127.0.0.1:{first}"))
        options = zenoh_options(f"tcp/127.0.0.1:{second}")
        async with Context("zenoh", **options) as ctx, Node("far", context=ctx) as node:
            with anyio.fail_after(WAIT):
                for name in ("/talker", "/server"):
                    assert await node.graph.wait_for_node(name, timeout=WAIT)
            sub = node.create_subscription(String, "chatter", qos=10)
            assert (await _next_message(sub)).data
            client = node.create_client(AddTwoInts, "add")
            response = await client.call(AddTwoInts.Request(a=2, b=3), timeout=WAIT)
            assert response.sum == 5
            action = node.create_action_client(Fibonacci, "fibonacci")
            with anyio.fail_after(WAIT):
                handle = await action.send_goal(Fibonacci.Goal(order=1))
                assert list((await handle.result()).sequence) == [0, 1]
            env = dict(os.environ, AIOROBO_TRANSPORT="zenoh")
            env["AIOROBO_CONNECT"] = f"tcp/127.0.0.1:{second}"
            env.pop("ZENOH_CONFIG_OVERRIDE", None)
            listed = await anyio.to_thread.run_sync(
                lambda: subprocess.run(
                    [sys.executable, "-m", "aiorobo.cli", "node", "list"],
                    capture_output=True,
                    text=True,
                    timeout=60,
                    env=env,
                )
            )
            assert {"/talker", "/server", "/far"} <= set(listed.stdout.split()), listed.stderr

            stop(middle)  # the router in the middle goes away, and comes back
            middle = start_router(first)
            before = sub.statistics().taken
            with anyio.fail_after(WAIT):
                while sub.statistics().taken <= before + 5:
                    await sub.receive()
            with anyio.fail_after(WAIT):  # the server's tokens come back through the router
                while True:
                    assert await client.wait_for_service(timeout=WAIT)
                    try:
                        response = await client.call(AddTwoInts.Request(a=4, b=5), timeout=WAIT)
                        break
                    except ServiceUnavailable:  # seen going away as the router went
                        await node.graph.wait_for_node("/server", timeout=WAIT)
            assert response.sum == 9
    finally:
        procs: list[subprocess.Popen[Any]] = [*reversed(peers), edge, middle]
        for proc in procs:
            stop(proc)
