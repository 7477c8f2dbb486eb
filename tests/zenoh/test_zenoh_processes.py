"""Nodes in separate processes through a loopback router, and what happens when one dies.

Every child process is stopped by its test (``finally``); each also exits after 60 s alone.
"""

from __future__ import annotations

import os
import signal
import time

import anyio
import pytest

from aiorobo import Context, Node, ServiceUnavailable
from aiorobo.testing import wait_until
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String
from tests.zenoh.zenoh_helpers import (
    LineReader,
    free_port,
    start_peer,
    start_router,
    stop,
    zenoh_options,
)

pytestmark = pytest.mark.anyio
WAIT = 15.0  # a bound for a loaded machine, not a target


@pytest.fixture
def anyio_backend() -> str:
    """Processes are the point here; one backend is enough (conformance covers both)."""
    return "asyncio"


def test_talker_and_listener_processes(router: str) -> None:
    listener = start_peer("listener", router)
    talker = start_peer("talker", router)
    try:
        lines = LineReader(listener)
        first = int(lines.wait_for("got ", WAIT).split()[1])
        later = int(lines.wait_for("got ", WAIT).split()[1])
        assert later > first
    finally:
        stop(talker)
        stop(listener)


async def test_killed_server_fails_calls_goals_and_leaves_the_graph(router: str) -> None:
    server = start_peer("server", router)
    talker = start_peer("talker", router)
    try:
        async with Context("zenoh", **zenoh_options(router)) as ctx, Node("c", context=ctx) as node:
            add = node.create_client(AddTwoInts, "add")
            slow = node.create_client(AddTwoInts, "slow")
            action = node.create_action_client(Fibonacci, "fibonacci")
            chatter = node.create_subscription(String, "chatter", qos=10)
            assert await action.wait_for_server(timeout=WAIT)
            assert await slow.wait_for_service(timeout=WAIT)
            assert (await add.call(AddTwoInts.Request(a=20, b=22), timeout=WAIT)).sum == 42
            goal = await action.send_goal(Fibonacci.Goal(order=20), timeout=WAIT)

            # both fail with ServiceUnavailable when the server dies, not with a timeout
            async def call_slow() -> None:
                with pytest.raises(ServiceUnavailable):
                    await slow.call(AddTwoInts.Request(a=1, b=1), timeout=60)

            async def goal_result() -> None:
                with pytest.raises(ServiceUnavailable):
                    await goal.result()

            with anyio.fail_after(WAIT):
                await chatter.receive()
            async with anyio.create_task_group() as tg:
                tg.start_soon(call_slow)
                tg.start_soon(goal_result)
                await anyio.wait_all_tasks_blocked()  # the call and the goal are in flight
                server.send_signal(signal.SIGKILL)
                await wait_until(
                    lambda: (
                        not node.graph.services("/add") and "/server" not in node.graph.node_names()
                    )
                )
            received = chatter.statistics().received
            # the talker in another process still reaches us
            await wait_until(lambda: chatter.statistics().received > received + 2)
    finally:
        stop(server)
        stop(talker)


async def test_hung_peer_leaves_the_graph_within_its_lease(router: str) -> None:
    server = start_peer("server", router, "1000")
    try:
        options = {**zenoh_options(router), "lease_ms": 1000}
        async with Context("zenoh", **options) as ctx, Node("c", context=ctx) as node:
            assert await node.graph.wait_for_node("/server", timeout=WAIT)
            os.kill(server.pid, signal.SIGSTOP)
            stopped = time.monotonic()
            await wait_until(lambda: "/server" not in node.graph.node_names())
            assert time.monotonic() - stopped < 3.0  # the 1 s lease, not a disconnect
    finally:
        if server.poll() is None:
            os.kill(server.pid, signal.SIGCONT)
        stop(server)


def test_router_restart_nodes_reconnect_and_traffic_resumes() -> None:
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    router = start_router(port)
    talker = start_peer("talker", endpoint)
    listener = None
    try:
        stop(router)
        router = start_router(port)
        listener = start_peer("listener", endpoint)
        lines = LineReader(listener)
        lines.wait_for("got ", 10.0)  # the talker found the new router, the listener through it
    finally:
        for proc in (listener, talker, router):
            if proc is not None:
                stop(proc)
