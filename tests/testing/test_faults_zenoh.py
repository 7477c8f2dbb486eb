"""Faults on Zenoh across processes (a loopback router, multicast off): a partition applied on
both sides, with graph events on both, and its healing; a crash that the other process sees as
a real vanish (the crashed node's liveliness tokens go).

A plane wraps its own process's transport: a partition filters what that process receives
and calls, and hides the other side in its graph, so a partition between two processes is
applied in each of them (here the other one gets ``partition`` / ``heal`` on its stdin).
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import anyio
import pytest

from aiorobo import Node, ServiceUnavailable
from aiorobo.testing import Faults, wait_until
from aiorobo.testing.processes import LineReader, stop_process
from aiorobo.testing.zenoh_router import router_process, zenoh_options
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio
WAIT = 30.0  # a bound for a loaded machine, not a target
PEER = Path(__file__).with_name("fault_peer.py")


@pytest.fixture
def anyio_backend() -> str:
    """Processes are the point here; one backend is enough."""
    return "asyncio"


@pytest.fixture(scope="module")
def router() -> Iterator[str]:
    pytest.importorskip("zenoh")
    with router_process() as endpoint:
        yield endpoint


class Peer:
    def __init__(self, endpoint: str) -> None:
        self.process = subprocess.Popen(
            [sys.executable, str(PEER), endpoint],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        self.lines = LineReader(self.process)

    def send(self, command: str) -> None:
        assert self.process.stdin is not None
        self.process.stdin.write(command + "\n")
        self.process.stdin.flush()

    async def wait_for(self, prefix: str) -> str:
        return await anyio.to_thread.run_sync(self.lines.wait_for, prefix, WAIT)

    def stop(self) -> None:
        if self.process.stdin is not None:
            self.process.stdin.close()
        stop_process(self.process)


@pytest.fixture
def peer(router: str) -> Iterator[Peer]:
    peer = Peer(router)
    try:
        yield peer
    finally:
        peer.stop()


async def test_partition_and_heal_across_processes(router: str, peer: Peer) -> None:
    await peer.wait_for("ready")
    async with Faults(**zenoh_options(router)) as faults:
        ctx = faults.context()
        async with ctx, Node("planner", context=ctx) as planner:
            status = planner.create_subscription(String, "/status", qos=10)
            planner.create_publisher(String, "/plan", qos=10)
            add = planner.create_client(AddTwoInts, "/add")
            with anyio.fail_after(WAIT):
                assert await add.wait_for_service()
                await status.receive()
                await peer.wait_for("planner back")  # the peer sees our endpoints
            gone: list[str] = []
            planner.graph.add_listener(
                lambda e: (
                    gone.append(e.kind.value)
                    if e.endpoint is not None and e.endpoint.node_fqn == "/controller"
                    else None
                )
            )

            partition = faults.partition({"/planner"}, {"/controller"})
            peer.send("partition")
            with anyio.fail_after(WAIT):
                await peer.wait_for("planner gone")  # their graph lost us
            # ours lost them at once: endpoints removed, no server, nothing received
            assert "endpoint_removed" in gone and "endpoint_added" not in gone
            assert planner.graph.count_publishers("/status") == 0
            assert "/controller" not in planner.graph.node_names()
            assert not add.service_is_ready()
            with pytest.raises(ServiceUnavailable):
                await add.call(AddTwoInts.Request(a=1, b=2), timeout=0.5)
            received = status.statistics().received
            with anyio.fail_after(WAIT):  # the peer keeps publishing: ten more /status
                await peer.wait_for("published")
                await peer.wait_for("published")
            assert status.statistics().received == received

            partition.heal()
            peer.send("heal")
            with anyio.fail_after(WAIT):
                await peer.wait_for("planner back")
                assert await add.wait_for_service()
                await wait_until(lambda: planner.graph.count_publishers("/status") == 1)
                while status.statistics().received == received:
                    await status.receive()
                assert (await add.call(AddTwoInts.Request(a=1, b=2))).sum == 3
            assert "endpoint_added" in gone


async def test_a_crash_is_a_vanish_for_the_other_process(router: str, peer: Peer) -> None:
    await peer.wait_for("ready")
    async with Faults(**zenoh_options(router)) as faults:
        ctx = faults.context()
        async with ctx, Node("planner", context=ctx) as planner:
            planner.create_publisher(String, "/plan", qos=10)
            with anyio.fail_after(WAIT):
                await peer.wait_for("planner back")
            crash = faults.crash("/planner")
            with anyio.fail_after(WAIT):
                await peer.wait_for("planner gone")  # its liveliness tokens went
            crash.restore()
            with anyio.fail_after(WAIT):
                await peer.wait_for("planner back")
