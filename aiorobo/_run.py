"""``aiorobo.run(*nodes)``: run nodes until SIGINT/SIGTERM, for scripts."""

from __future__ import annotations

import asyncio
import logging
import signal
import sys
from collections.abc import Sequence
from contextlib import AsyncExitStack
from typing import TYPE_CHECKING, Any

import anyio

from aiorobo._errors import LoopRunningError
from aiorobo.args import parse_ros_args

if TYPE_CHECKING:
    from aiorobo._context import Context
    from aiorobo._node import Node

__all__ = ["refuse_inside_a_loop", "run", "run_async"]


async def run_async(
    *nodes: Node,
    context: Context | None = None,
    duration: float | None = None,
    handle_signals: bool = True,
) -> None:
    """Run ``nodes`` until SIGINT/SIGTERM (or for ``duration`` seconds), then close them all.

    Each node closes within its grace period; handlers that do not stop are named in the log.
    """
    async with AsyncExitStack() as stack:
        if context is not None:
            await stack.enter_async_context(context)
        for node in nodes:
            if context is not None and node.requested_context is None:
                node.bind(context)
            await stack.enter_async_context(node)
        with anyio.move_on_after(duration):
            if handle_signals:
                with anyio.open_signal_receiver(signal.SIGINT, signal.SIGTERM) as signals:
                    async for signum in signals:
                        name = signal.Signals(signum).name
                        for node in nodes:
                            node.logger.info("%s received: shutting down", name)
                        break
            else:
                await anyio.sleep_forever()


def _log_to_console(level: str | None) -> None:
    """Print log records on stderr as rclpy does, unless the application set logging up."""
    root = logging.getLogger()
    if not root.handlers:
        logging.basicConfig(
            level=(level or "INFO").upper(),
            format="[%(levelname)s] [%(created).6f] [%(name)s]: %(message)s",
        )


def _loop_running() -> bool:
    try:
        asyncio.get_running_loop()
    except RuntimeError:
        pass
    else:
        return True
    trio = sys.modules.get("trio")
    if trio is None:
        return False
    try:
        trio.lowlevel.current_trio_token()
    except RuntimeError:
        return False
    return True


def refuse_inside_a_loop() -> None:
    """Raise :class:`~aiorobo.LoopRunningError` when an event loop already runs here."""
    if _loop_running():
        raise LoopRunningError(
            "aiorobo.run() starts an event loop, and one already runs here (Jupyter, or an "
            "async function): use `await node.start()` or `await aiorobo.run_async(node)`"
        )


def run(
    *nodes: Node,
    args: Sequence[str] | None = None,
    backend: str = "asyncio",
    context: Context | None = None,
    duration: float | None = None,
    **backend_options: Any,
) -> None:
    """Run ``nodes`` until SIGINT/SIGTERM: the entry point of a script.

    On a signal every node closes within its grace period; if a handler does not stop in
    time (it ignores cancellation), it is named in the log and the process exits with status
    3, so that a script always ends.

    ROS-style arguments are read from ``sys.argv`` after ``--ros-args`` (or from ``args``) and
    applied to every node: remaps, ``-p`` parameters, ``__ns``/``__node``.
    """
    refuse_inside_a_loop()
    argv = list(sys.argv[1:] if args is None else args)
    ros_args = parse_ros_args(argv)
    if ros_args.remaps or ros_args.parameters or ros_args.params_files:
        for node in nodes:
            node.apply_args(ros_args)
    for node in nodes:
        node.exit_when_stuck = True
    _log_to_console(ros_args.log_level)
    anyio.run(
        lambda: run_async(*nodes, context=context, duration=duration),
        backend=backend,
        backend_options=backend_options or None,
    )
