"""What every example shares: ``--zenoh`` / ``--router`` flags, logging to stdout, a context.

The examples run on the in-memory transport by default (every node in one process). With
``--zenoh`` they use the Zenoh transport and connect to a router (start one with
``aiorobo router``; ``--router`` says where it listens, ``tcp/127.0.0.1:7447`` by default).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from aiorobo import Context

HERE = Path(__file__).resolve().parent
DEFAULT_ROUTER = "tcp/127.0.0.1:7447"


def parser(description: str) -> argparse.ArgumentParser:
    """An argument parser with the transport flags every example takes."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--zenoh", action="store_true", help="use the Zenoh transport")
    p.add_argument("--router", default=DEFAULT_ROUTER, help="the Zenoh router to connect to")
    return p


def context(args: argparse.Namespace) -> Context:
    """The context the example's nodes share; logs go to stdout as ``[node] message``."""
    logging.basicConfig(
        level=logging.INFO, format="[%(name)s] %(message)s", stream=sys.stdout, force=True
    )
    if args.zenoh:
        # loopback only, multicast scouting off (the Zenoh transport's defaults)
        return Context(transport="zenoh", connect=[args.router], listen=["tcp/127.0.0.1:0"])
    return Context(transport="memory")


def load_my_robot_interfaces() -> dict[str, type]:
    """The ROS 2 Topics-Services-Actions chapter's custom interfaces (RobotStatus, SetMode,
    Navigate), built at runtime."""
    import aiorobo

    return aiorobo.load_interfaces(HERE / "my_robot_interfaces")
