"""The ``aiorobo`` command line (typer + rich), thin over the public API and ``aiorobo.tools``."""

from __future__ import annotations

import sys

from aiorobo.cli._app import app

__all__ = ["app", "main"]

#: optional dependencies -> the extra that installs them
_EXTRAS = {
    "mcap": "bag",
    "zstandard": "bag",
    "lz4": "bag",
    "websockets": "bag",
    "zenoh": "zenoh",
    "xxhash": "zenoh",
}


def main() -> None:
    """Entry point of the ``aiorobo`` script."""
    try:
        app(prog_name="aiorobo")
    except ModuleNotFoundError as exc:
        extra = _EXTRAS.get((exc.name or "").split(".")[0])
        if extra is None:
            raise
        print(
            f"error: this command needs the '{exc.name}' package: pip install 'aiorobo[{extra}]'",
            file=sys.stderr,
        )
        sys.exit(2)
    sys.exit(0)
