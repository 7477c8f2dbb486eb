"""The ``aiorobo`` command line (typer + rich), thin over the public API and ``aiorobo.tools``."""

from __future__ import annotations

import sys

from aiorobo.cli._app import app

__all__ = ["app", "main"]


def main() -> None:
    """Entry point of the ``aiorobo`` script."""
    app(prog_name="aiorobo")
    sys.exit(0)
