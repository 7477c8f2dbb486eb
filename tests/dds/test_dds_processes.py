"""aiorobo nodes in separate processes on DDS: talker, server and action server in their own
processes, listener and clients here; a server killed with -9 leaves the graph within its
lease and the call pending on it fails with ServiceUnavailable."""

from __future__ import annotations

import sys
from pathlib import Path

import anyio
import pytest

from aiorobo import Context, Node, ServiceUnavailable
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String
from tests.dds.dds_helpers import dds_options, session_domain
from tests.dds.peer_process import run_peer

pytestmark = pytest.mark.anyio
WAIT = 60.0  # generous: three peer processes start at once on a loaded machine
PEER = Path(__file__).parent / "aiorobo_peer.py"


def _peer(role: str) -> list[str]:
    return [sys.executable, str(PEER), role, str(session_domain())]


async def test_talker_server_and_action_server_in_other_processes() -> None:
    async with (
        run_peer(_peer("talker")) as talker,
        run_peer(_peer("server")) as server,
        run_peer(_peer("action_server")) as action_server,
        Context("dds", **dds_options()) as ctx,
        Node("here", context=ctx) as node,
    ):
        for peer in (talker, server, action_server):
            await peer.expect("READY", timeout=WAIT)
        sub = node.create_subscription(String, "chatter", qos=10)
        with anyio.fail_after(WAIT):
            got = [(await sub.receive()).data for _ in range(3)]
        first = int(got[0].split()[1])
        assert got == [f"aiorobo {n}" for n in range(first, first + 3)]
        client = node.create_client(AddTwoInts, "add_two_ints")
        assert await client.wait_for_service(timeout=WAIT)
        assert (await client.call(AddTwoInts.Request(a=20, b=22), timeout=WAIT)).sum == 42
        action = node.create_action_client(Fibonacci, "fibonacci")
        assert await action.wait_for_server(timeout=WAIT)
        with anyio.fail_after(WAIT):
            async with action.send_goal(Fibonacci.Goal(order=5)) as goal:
                feedback = [list(f.partial_sequence) async for f in goal]
                result = await goal.result()
        assert list(result.sequence) == [0, 1, 1, 2, 3, 5] and feedback
        assert {"/peer_talker", "/peer_server", "/peer_action_server"} <= set(
            node.graph.node_names()
        )


async def test_a_killed_server_process_fails_the_pending_call_within_its_lease() -> None:
    async with (
        run_peer(_peer("server")) as server,
        Context("dds", **dds_options()) as ctx,
        Node("caller", context=ctx) as node,
    ):
        await server.expect("READY", timeout=WAIT)
        client = node.create_client(AddTwoInts, "add_two_ints")
        assert await client.wait_for_service(timeout=WAIT)
        assert await node.graph.wait_for_node("/peer_server", timeout=WAIT)
        failed: list[ServiceUnavailable] = []

        async def call() -> None:
            try:
                await client.call(AddTwoInts.Request(a=-1, b=0), timeout=WAIT * 2)
            except ServiceUnavailable as exc:
                failed.append(exc)

        async with anyio.create_task_group() as tg:
            tg.start_soon(call)
            await server.expect("HOLDING", timeout=WAIT)
            server.kill()
        assert failed, "the pending call did not fail with ServiceUnavailable"
        with anyio.fail_after(WAIT):
            while "/peer_server" in node.graph.node_names():
                await anyio.sleep(0.05)
        assert not client.service_is_ready()
