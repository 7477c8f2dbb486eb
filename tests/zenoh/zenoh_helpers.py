"""Helpers for Zenoh tests: free loopback ports, a router subprocess, child processes."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

# the router and port helpers are the reliability tools' own
from aiorobo.tools.reliability.soak import free_port, router_process, start_router
from aiorobo.tools.reliability.soak import stop_process as stop
from aiorobo.tools.reliability.soak import zenoh_options as soak_options

__all__ = [
    "LineReader",
    "free_port",
    "router_process",
    "start_peer",
    "start_router",
    "stop",
    "zenoh_options",
]

PYTHON = sys.executable
HERE = Path(__file__).parent


def zenoh_options(endpoint: str) -> dict[str, object]:
    """Transport options for a peer of the router at ``endpoint`` (loopback only, multicast
    scouting off), for ``Context("zenoh", **options)``."""
    options = soak_options(endpoint)
    del options["transport"]
    return options


def start_peer(role: str, endpoint: str, *args: str) -> subprocess.Popen[str]:
    """Start tests/zenoh/zenoh_peer.py in ``role``; waits for its "ready" line."""
    proc = subprocess.Popen(
        [PYTHON, str(HERE / "zenoh_peer.py"), role, endpoint, *args],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        if line.startswith("ready"):
            return proc
    stop(proc)
    raise AssertionError(f"peer {role} did not start")


class LineReader:
    """Reads a child's stdout on a thread of its own; ``wait_for`` a line with a prefix."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        import queue
        import threading

        self.lines: queue.Queue[str] = queue.Queue()
        assert proc.stdout is not None
        stdout = proc.stdout

        def pump() -> None:
            for line in stdout:
                self.lines.put(line.rstrip("\n"))

        threading.Thread(target=pump, daemon=True).start()

    def wait_for(self, prefix: str, timeout: float) -> str:
        """The next line starting with ``prefix``; AssertionError after ``timeout`` s."""
        import queue

        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"no line starting with {prefix!r} within {timeout} s")
            try:
                line = self.lines.get(timeout=left)
            except queue.Empty:
                continue
            if line.startswith(prefix):
                return line
