"""Node logs on the console, as rclpy prints them, wherever the node runs.

A node's logger also feeds ``/rosout``; a handler of its own would keep Python's last-resort
output from ever printing its records, so scripts and notebooks outside :func:`aiorobo.run`
saw nothing, handler failures included. Every node logger therefore gets one
:class:`ConsoleHandler`, which prints on ``stderr`` in rclpy's format unless the application
has configured logging itself (a handler on the root logger): then the record propagates there
and is printed once, the application's way.
"""

from __future__ import annotations

import logging
import sys

__all__ = ["ConsoleHandler", "attach_console"]

#: rclpy's console format: ``[INFO] [1700000000.123456] [talker]: Hello``
CONSOLE_FORMAT = "[%(levelname)s] [%(created).6f] [%(name)s]: %(message)s"


class ConsoleHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """Prints a node's records on ``sys.stderr`` (looked up at each record, so that pytest's
    and Jupyter's replacements of it are honoured) while the root logger has no handler."""

    def __init__(self) -> None:
        super().__init__()
        self.setFormatter(logging.Formatter(CONSOLE_FORMAT))

    def emit(self, record: logging.LogRecord) -> None:
        if logging.getLogger().handlers or getattr(record, "aiorobo_console", False):
            return  # the application's logging prints it, or a parent node's handler did
        record.aiorobo_console = True
        self.stream = sys.stderr
        super().emit(record)


def attach_console(logger: logging.Logger) -> None:
    """Give ``logger`` its console handler (once), at ROS's default severity INFO unless a
    level was set."""
    if not any(isinstance(h, ConsoleHandler) for h in logger.handlers):
        logger.addHandler(ConsoleHandler())
    if logger.level == logging.NOTSET:
        logger.setLevel(logging.INFO)
