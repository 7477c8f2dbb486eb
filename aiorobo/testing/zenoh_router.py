"""A loopback Zenoh router in a subprocess, for tests: start, wait until it listens, stop.

The router listens only on ``tcp/127.0.0.1:PORT`` with multicast scouting off, and
:func:`zenoh_options` gives the :class:`~aiorobo.Context` options of a loopback-only peer of
it, so that no test ever sends traffic anywhere else::

    with router_process() as endpoint:
        async with Context(**zenoh_options(endpoint)) as ctx: ...

The router runs in the subprocess: this process needs no Zenoh binding to start it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from aiorobo.testing.processes import free_port, stop_process, wait_for_port

__all__ = [
    "ROUTER_START_TIMEOUT",
    "router_environment",
    "router_process",
    "start_router",
    "zenoh_options",
]

#: How long :func:`start_router` waits for the router to listen (a loaded machine is slow to
#: start a Python process that imports Zenoh).
ROUTER_START_TIMEOUT = 60.0

#: Zenoh's environment variables that would point a test at another configuration.
_ZENOH_CONFIG_VARIABLES = (
    "ZENOH_CONFIG_OVERRIDE",
    "ZENOH_ROUTER_CONFIG_URI",
    "ZENOH_SESSION_CONFIG_URI",
)


def zenoh_options(endpoint: str) -> dict[str, Any]:
    """``Context(**zenoh_options(endpoint))``: a loopback-only Zenoh peer of the router at
    ``endpoint`` (multicast scouting off, listening on an ephemeral loopback port)."""
    return {
        "transport": "zenoh",
        "connect": [endpoint],
        "listen": ["tcp/127.0.0.1:0"],
        "config": {"scouting/multicast/enabled": False},
    }


def router_environment() -> dict[str, str]:
    """This process's environment without Zenoh's configuration variables."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    for key in _ZENOH_CONFIG_VARIABLES:
        env.pop(key, None)
    return env


def start_router(
    port: int, *extra: str, timeout: float = ROUTER_START_TIMEOUT
) -> subprocess.Popen[bytes]:
    """A router subprocess listening on ``tcp/127.0.0.1:port`` (``extra`` goes to its command
    line), returned once it accepts connections; ``RuntimeError`` (with its output) if it exits
    or does not listen within ``timeout`` seconds. Stop it with
    :func:`~aiorobo.testing.processes.stop_process`."""
    command = [
        sys.executable,
        "-m",
        "aiorobo.transport.zenoh.router",
        "--listen",
        f"tcp/127.0.0.1:{port}",
        *extra,
    ]
    # output to a file, not a pipe: a router that logs a lot never blocks on a full pipe
    with tempfile.TemporaryFile() as log:
        process = subprocess.Popen(
            command, stdout=log, stderr=subprocess.STDOUT, env=router_environment()
        )
        try:
            wait_for_port(port, process=process, timeout=timeout)
        except RuntimeError as exc:
            stop_process(process)
            log.seek(0)
            output = log.read().decode(errors="replace").strip()
            raise RuntimeError(f"{exc}; router output: {output or '(none)'}") from None
    return process


@contextmanager
def router_process(port: int | None = None) -> Iterator[str]:
    """A router for the duration of a block (on ``port``, or a free one); yields its
    endpoint ``tcp/127.0.0.1:PORT`` and stops the router at the end."""
    port = port or free_port()
    process = start_router(port)
    try:
        yield f"tcp/127.0.0.1:{port}"
    finally:
        stop_process(process)
