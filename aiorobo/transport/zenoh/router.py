"""``python -m aiorobo.transport.zenoh.router``: run a Zenoh router (see :mod:`._router`)."""

from __future__ import annotations

from aiorobo.transport.zenoh._router import main, run_router

__all__ = ["main", "run_router"]

if __name__ == "__main__":
    raise SystemExit(main())
