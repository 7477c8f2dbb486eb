"""Helpers for the CLI tests: running `aiorobo` as a subprocess, and a Zenoh graph of sample
processes (a loopback router on a free port; multicast scouting off, as every session here)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

from aiorobo.testing.processes import free_port, interrupt_process, wait_for_port

SAMPLES = Path(__file__).resolve().parent / "sample_nodes.py"
COMMAND = [sys.executable, "-m", "aiorobo.cli"]
#: commands run at once by run_many (each is a Python process with a Zenoh session)
PARALLEL_COMMANDS = 4


#: per command: generous, because a loaded machine starts Python processes slowly
CLI_TIMEOUT = 120.0


def run_cli(
    args: Sequence[str], env: dict[str, str] | None = None, timeout: float = CLI_TIMEOUT
) -> subprocess.CompletedProcess[str]:
    """``aiorobo ARGS`` to its end (bounded by ``timeout``)."""
    return subprocess.run(
        [*COMMAND, *args], capture_output=True, text=True, timeout=timeout, env=env
    )


def run_many(
    commands: dict[str, Sequence[str]], env: dict[str, str] | None = None
) -> dict[str, subprocess.CompletedProcess[str]]:
    """Several commands at once (they only read the graph), by name; a few at a time, so that
    each one's timeout holds on a loaded machine."""
    with ThreadPoolExecutor(max_workers=min(len(commands), PARALLEL_COMMANDS)) as pool:
        futures = {name: pool.submit(run_cli, args, env) for name, args in commands.items()}
        return {name: future.result() for name, future in futures.items()}


def start(args: Sequence[str], env: dict[str, str] | None = None) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [*COMMAND, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def stop(process: subprocess.Popen[str], timeout: float = 20) -> tuple[str, str]:
    """SIGINT, then kill if it does not end; returns (stdout, stderr)."""
    return interrupt_process(process, timeout)


def zenoh_available() -> bool:
    try:
        import aiorobo.transport.zenoh  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass
class ZenohGraph:
    """A router and sample nodes in other processes; ``env`` points commands at them."""

    endpoint: str
    env: dict[str, str]


@pytest.fixture(scope="module")
def zenoh_graph() -> Iterator[ZenohGraph]:
    if not zenoh_available():
        pytest.skip("the zenoh transport is not available")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    env = dict(os.environ, AIOROBO_TRANSPORT="zenoh", AIOROBO_CONNECT=endpoint)
    env.pop("ZENOH_SESSION_CONFIG_URI", None)
    env.pop("ZENOH_CONFIG_OVERRIDE", None)
    router = start(["router", "--listen", endpoint], env)
    processes = [router]
    try:
        wait_for_port(int(endpoint.rsplit(":", 1)[1]), process=router)
        processes.append(start(["run", f"{SAMPLES}:talker", "-p", "rate:=20.0"], env))
        processes.append(start(["run", f"{SAMPLES}:servers"], env))
        graph = ZenohGraph(endpoint, env)
        _wait_for_nodes(graph, {"/talker", "/servers"})
        yield graph
    finally:
        for process in reversed(processes):
            stop(process)


def _wait_for_nodes(graph: ZenohGraph, names: set[str], timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        result = run_cli(["node", "list"], graph.env)
        if names <= set(result.stdout.split()):
            return
        time.sleep(0.2)
    raise RuntimeError(f"the sample nodes did not appear: {result.stdout!r} {result.stderr!r}")
