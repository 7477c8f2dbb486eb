"""Fixtures of the CLI tests (the helpers live in cli_helpers.py)."""

from __future__ import annotations

from tests.cli.cli_helpers import zenoh_graph

__all__ = ["zenoh_graph"]
