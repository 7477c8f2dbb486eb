"""A Zenoh router for aiorobo nodes (zenoh-python in router mode), like rmw_zenoh's rmw_zenohd.

``run_router(listen=["tcp/127.0.0.1:7447"])`` opens the router, prints one line saying where it
listens, and serves until SIGINT or SIGTERM (or until ``stop`` is set). ``connect`` meshes it
with other routers (robots, a base station, the cloud): each is retried for ever.
"""

from __future__ import annotations

import json
import signal
import sys
import threading
from collections.abc import Sequence
from types import FrameType
from typing import Any, TextIO

import zenoh

from aiorobo.transport.zenoh._config import router_config

__all__ = ["main", "run_router"]


def run_router(
    listen: Sequence[str] | None = None,
    *,
    connect: Sequence[str] | None = None,
    config_file: str | None = None,
    stop: threading.Event | None = None,
    out: TextIO | None = None,
) -> int:
    """Serve as a Zenoh router until SIGINT/SIGTERM (or ``stop``); returns an exit code."""
    stop = stop if stop is not None else threading.Event()
    out = out if out is not None else sys.stdout
    previous: dict[signal.Signals, Any] = {}
    if threading.current_thread() is threading.main_thread():

        def on_signal(signum: int, frame: FrameType | None) -> None:
            stop.set()

        for signum in (signal.SIGINT, signal.SIGTERM):
            previous[signum] = signal.signal(signum, on_signal)
    try:
        config = router_config(listen=listen, connect=connect, config_file=config_file)
        session = zenoh.open(config)
    except Exception as exc:
        print(f"aiorobo router: cannot start: {exc}", file=sys.stderr, flush=True)
        return 1
    try:
        where = ", ".join(json.loads(config.get_json("listen/endpoints")) or [])
        meshed = ", ".join(connect or [])
        also = f", meshing with {meshed}" if meshed else ""
        print(f"aiorobo router {session.zid()} listening on {where}{also}", file=out, flush=True)
        while not stop.wait(0.1):
            pass
    finally:
        _close(session)
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    return 0


def _close(session: Any) -> None:
    session.close()


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m aiorobo.transport.zenoh.router [--listen EP]... [--config FILE]``."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m aiorobo.transport.zenoh.router",
        description="A Zenoh router for aiorobo (and rmw_zenoh) nodes.",
    )
    parser.add_argument(
        "--listen",
        action="append",
        help="an endpoint to listen on (repeatable; default tcp/127.0.0.1:7447)",
    )
    parser.add_argument(
        "--connect",
        action="append",
        help="another router to mesh with (repeatable), e.g. tcp/127.0.0.1:7448",
    )
    parser.add_argument("--config", help="a Zenoh router configuration file (JSON5)")
    args = parser.parse_args(argv)
    return run_router(args.listen, connect=args.connect, config_file=args.config)
