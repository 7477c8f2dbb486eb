"""Helpers for Zenoh tests: free loopback ports, a router subprocess, child processes."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

PYTHON = sys.executable
HERE = Path(__file__).parent


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def start_router(port: int) -> subprocess.Popen[str]:
    """Start `python -m aiorobo.transport.zenoh.router` on 127.0.0.1:port; wait until ready."""
    proc = subprocess.Popen(
        [PYTHON, "-m", "aiorobo.transport.zenoh.router", "--listen", f"tcp/127.0.0.1:{port}"],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "ZENOH_CONFIG_OVERRIDE": "", "ZENOH_ROUTER_CONFIG_URI": ""},
    )
    assert proc.stdout is not None
    line = proc.stdout.readline()
    assert "listening on" in line, line
    return proc


def stop(proc: subprocess.Popen[str], timeout: float = 5.0) -> None:
    """Terminate ``proc`` (kill it if it does not stop within ``timeout``)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout)


@contextmanager
def router_process(port: int | None = None) -> Iterator[str]:
    """A router for the duration of a block; yields its endpoint."""
    port = port or free_port()
    proc = start_router(port)
    try:
        yield f"tcp/127.0.0.1:{port}"
    finally:
        stop(proc)


def zenoh_options(endpoint: str) -> dict[str, object]:
    """Transport options for a peer of the router at ``endpoint`` (loopback only)."""
    return {
        "connect": [endpoint],
        "listen": ["tcp/127.0.0.1:0"],
        "config": {"scouting/multicast/enabled": False},
    }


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
