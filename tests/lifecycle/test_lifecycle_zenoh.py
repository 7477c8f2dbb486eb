"""Managed nodes in other processes, over Zenoh through a loopback router (multicast scouting
off): the ROS 2 services called with raw clients in lifecycle_msgs' types, transition events,
the manager bringing three nodes up in order (and stopping at a failing on_configure), and
``aiorobo lifecycle`` as subprocesses."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import AsyncIterator, Iterator
from dataclasses import dataclass
from pathlib import Path

import anyio
import pytest

import aiorobo
from aiorobo import Context, Node
from aiorobo.lifecycle import LifecycleEvent, LifecycleManager, State, manage
from interfaces.lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState

NODES = Path(__file__).resolve().parent / "lifecycle_nodes.py"
COMMAND = [sys.executable, "-m", "aiorobo.cli"]
DOMAIN = "47"  # keeps these nodes apart from other tests' on the shared router
CHAIN = ("map", "planner", "controller")


@dataclass
class Graph:
    endpoint: str
    env: dict[str, str]


def cli(graph: Graph, *args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*COMMAND, *args], capture_output=True, text=True, timeout=timeout, env=graph.env
    )


@pytest.fixture(scope="module")
def graph(zenoh_router: str) -> Iterator[Graph]:
    env = dict(os.environ, AIOROBO_TRANSPORT="zenoh", AIOROBO_CONNECT=zenoh_router)
    env.update(ROS_DOMAIN_ID=DOMAIN, PYTHONUNBUFFERED="1")
    env.pop("ZENOH_SESSION_CONFIG_URI", None)
    env.pop("ZENOH_CONFIG_OVERRIDE", None)
    runs = [
        ["run", f"{NODES}:camera"],
        ["run", f"{NODES}:chain", "--ns", "/good"],
        ["run", f"{NODES}:chain", "--ns", "/bad", "-p", "fail:=planner"],
    ]
    processes = [
        subprocess.Popen(
            [*COMMAND, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
        )
        for args in runs
    ]
    graph = Graph(zenoh_router, env)
    try:
        wanted = {"/camera", *(f"/{ns}/{n}" for ns in ("good", "bad") for n in CHAIN)}
        deadline = time.monotonic() + 60
        found: set[str] = set()
        while time.monotonic() < deadline and not wanted <= found:
            found = set(cli(graph, "lifecycle", "nodes").stdout.split())
        assert wanted <= found, f"managed nodes not found: {wanted - found}"
        yield graph
    finally:
        for process in processes:
            process.terminate()
        for process in processes:
            try:
                process.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.communicate()


@pytest.fixture
async def node(graph: Graph) -> AsyncIterator[Node]:
    context = Context(
        transport="zenoh",
        domain_id=int(DOMAIN),
        connect=[graph.endpoint],
        listen=["tcp/127.0.0.1:0"],
    )
    async with context, Node("tester", context=context) as tester:
        yield tester


@pytest.mark.anyio
async def test_raw_services_and_transition_events(node: Node) -> None:
    change = node.create_client(ChangeState, "/camera/change_state")
    get = node.create_client(GetState, "/camera/get_state")
    available = node.create_client(GetAvailableTransitions, "/camera/get_available_transitions")
    assert await change.wait_for_service(timeout=30) and await get.wait_for_service(timeout=30)
    events = manage(node, "/camera").transitions()
    await node.graph.wait_for_publishers("/camera/transition_event", 1, timeout=30)

    async def state() -> str:
        return str((await get.call(GetState.Request(), timeout=10)).current_state.label)

    async def set_state(label: str = "", id: int = 0) -> bool:
        request = ChangeState.Request(transition={"id": id, "label": label})  # type: ignore[arg-type]
        return bool((await change.call(request, timeout=10)).success)

    assert await state() == "unconfigured"
    assert await set_state("activate") is False  # not valid now: refused, state unchanged
    assert await set_state(id=77) is False
    assert await state() == "unconfigured"
    listed = (
        await available.call(GetAvailableTransitions.Request(), timeout=10)
    ).available_transitions
    assert [(t.transition.id, t.transition.label) for t in listed] == [
        (1, "configure"),
        (5, "shutdown"),
    ]
    assert await set_state(id=1) is True
    assert await set_state("activate") is True
    assert await state() == "active"
    assert await set_state("deactivate") is True and await set_state("cleanup") is True
    seen: list[LifecycleEvent] = []
    with anyio.fail_after(30):
        async for event in events:
            seen.append(event)
            if len(seen) == 8:
                break
    assert [(int(e.transition), e.goal.label) for e in seen] == [
        (1, "configuring"),
        (10, "inactive"),
        (3, "activating"),
        (30, "active"),
        (4, "deactivating"),
        (40, "inactive"),
        (2, "cleaningup"),
        (20, "unconfigured"),
    ]


@pytest.mark.anyio
async def test_manager_brings_three_nodes_up_in_order(node: Node) -> None:
    names = [f"/good/{n}" for n in CHAIN]
    streams = {name: manage(node, name).transitions() for name in names}
    for name in names:
        await node.graph.wait_for_publishers(f"{name}/transition_event", 1, timeout=30)
    manager = LifecycleManager(node, names, timeout=30)
    await manager.startup()
    assert [await client.state() for client in manager.clients] == [State.ACTIVE] * 3
    await manager.reset()
    assert [await client.state() for client in manager.clients] == [State.UNCONFIGURED] * 3
    stamps: list[tuple[int, str, str]] = []
    with anyio.fail_after(30):
        for name, stream in streams.items():
            async for event in stream:
                stamps.append((event.timestamp, name, event.goal.label))
                if len([s for s in stamps if s[1] == name]) == 8:
                    break
    ordered = [(name, goal) for _, name, goal in sorted(stamps)]
    reached = [step for step in ordered if step[1] in ("inactive", "active", "unconfigured")]
    assert reached[:6] == [
        ("/good/map", "inactive"),
        ("/good/planner", "inactive"),
        ("/good/controller", "inactive"),
        ("/good/map", "active"),
        ("/good/planner", "active"),
        ("/good/controller", "active"),
    ]
    assert reached[6:9] == [  # down in reverse order
        ("/good/controller", "inactive"),
        ("/good/planner", "inactive"),
        ("/good/map", "inactive"),
    ]


@pytest.mark.anyio
async def test_a_failing_on_configure_stops_the_bring_up_with_its_reason(node: Node) -> None:
    names = [f"/bad/{n}" for n in CHAIN]
    manager = LifecycleManager(node, names, timeout=30)
    with pytest.raises(aiorobo.TransitionFailed) as caught:
        await manager.startup()
    assert caught.value.node == "/bad/planner"
    assert "planner has no map file" in str(caught.value) and "configure" in str(caught.value)
    states = [await client.state() for client in manager.clients]
    assert states == [State.INACTIVE, State.UNCONFIGURED, State.UNCONFIGURED]
    await manager.reset()
    assert await manager.clients[0].state() is State.UNCONFIGURED


def test_cli_verbs_and_output(graph: Graph) -> None:
    nodes = cli(graph, "lifecycle", "nodes")
    assert nodes.returncode == 0
    assert {"/camera", "/good/map", "/bad/controller"} <= set(nodes.stdout.split())
    assert cli(graph, "lifecycle", "nodes", "-c").stdout.strip().isdigit()
    get = cli(graph, "lifecycle", "get", "/camera")
    assert (get.returncode, get.stdout) == (0, "unconfigured [1]\n"), get.stderr
    every = cli(graph, "lifecycle", "get").stdout.splitlines()
    assert "/camera: unconfigured [1]" in every and every == sorted(every)
    listed = cli(graph, "lifecycle", "list", "/camera")
    assert listed.stdout == (
        "- configure [1]\n\tStart: unconfigured\n\tGoal: configuring\n"
        "- shutdown [5]\n\tStart: unconfigured\n\tGoal: shuttingdown\n"
    )
    assert cli(graph, "lifecycle", "list", "/camera", "-a").stdout.count("- ") == 25
    bad = cli(graph, "lifecycle", "set", "/camera", "activate")
    assert bad.returncode == 1
    assert bad.stderr == (
        "Unknown transition requested, available ones are:\n- configure [1]\n- shutdown [5]\n"
    )
    done = cli(graph, "lifecycle", "set", "/camera", "configure")
    assert (done.returncode, done.stdout) == (0, "Transitioning successful\n"), done.stderr
    assert cli(graph, "lifecycle", "get", "camera").stdout == "inactive [2]\n"
    by_id = cli(graph, "lifecycle", "set", "/camera", "2")  # cleanup
    assert by_id.stdout == "Transitioning successful\n"
    missing = cli(graph, "lifecycle", "get", "/nobody")
    assert (missing.returncode, missing.stderr) == (1, "Node not found\n")
    failing = cli(graph, "lifecycle", "set", "/bad/planner", "configure")
    assert (failing.returncode, failing.stderr) == (1, "Transitioning failed\n")
