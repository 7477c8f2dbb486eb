"""Helpers for Zenoh tests: the peer processes of zenoh_peer.py, over aiorobo.testing's port,
router and process helpers."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from aiorobo.testing.processes import LineReader, free_port
from aiorobo.testing.processes import stop_process as stop
from aiorobo.testing.zenoh_router import router_process, start_router
from aiorobo.testing.zenoh_router import zenoh_options as context_options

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


def zenoh_options(endpoint: str) -> dict[str, Any]:
    """Transport options for a peer of the router at ``endpoint`` (loopback only, multicast
    scouting off), for ``Context("zenoh", **options)``."""
    options = context_options(endpoint)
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
