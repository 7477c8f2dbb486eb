"""The entry point of ``python -m aiorobo.tools.reliability``: soak, overload, fuzz, report
(and ``worker``, one process of a Zenoh soak)."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence

import anyio

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m aiorobo.tools.reliability",
        description="aiorobo reliability runs: load, faults and bad input, with figures.",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    soak = commands.add_parser("soak", help="mixed traffic for a while; prints the figures")
    soak.add_argument("--duration", type=float, default=60.0)
    soak.add_argument("--transport", choices=["memory", "zenoh", "both"], default="both")
    report = commands.add_parser("report", help="every check, short; prints the report")
    report.add_argument("--duration", type=float, default=4.0)
    peer = commands.add_parser("peer", help=argparse.SUPPRESS)
    peer.add_argument("role", choices=["talker", "listener", "server"])
    peer.add_argument("endpoint")
    worker = commands.add_parser("worker", help=argparse.SUPPRESS)
    worker.add_argument("--endpoint", required=True)
    worker.add_argument("--part", type=int, required=True)
    worker.add_argument("--parts", type=int, required=True)
    worker.add_argument("--duration", type=float, required=True)
    worker.add_argument("--drain", type=float, default=1.0)
    worker.add_argument("--scale", type=float, default=1.0)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; the exit code is 1 when a check failed, 2 on bad arguments."""
    args = _parser().parse_args(argv)
    if args.command == "peer":
        from aiorobo.tools.reliability.faults import run_peer

        anyio.run(run_peer, args.role, args.endpoint)
        return 0
    if args.command == "worker":
        from aiorobo.tools.reliability.soak import run_worker

        result = anyio.run(
            run_worker, args.endpoint, args.part, args.parts, args.duration, args.drain,
            args.scale,
        )  # fmt: skip
        print("result " + json.dumps(result), flush=True)
        return 0
    from aiorobo.tools.reliability.report import run_report, run_soaks

    if args.command == "soak":
        transports = ["memory", "zenoh"] if args.transport == "both" else [args.transport]
        report = run_soaks(args.duration, transports)
    else:
        report = run_report(args.duration)
    print("\n".join(report.lines()), flush=True)
    return 1 if report.problems() else 0
