"""`aiorobo` commands: bag (placeholder until the owner fills it in)."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add this module's commands to the `aiorobo` application."""
