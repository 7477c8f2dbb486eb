"""Help-text tweaks of the command line.

typer shows a type beside every option, so flags read ``--once <bool>`` as if they took a
value. Flags are shown bare, as ``ros2`` shows them: ``--once``.
"""

from __future__ import annotations

from typing import Any

import typer.core

__all__ = ["show_flags_bare"]


def show_flags_bare() -> None:
    """Make typer's help show no type for boolean flags (idempotent)."""
    option = typer.core.TyperOption
    if getattr(option, "_aiorobo_flags_bare", False):
        return
    typed = option.display_type_rich

    def display_type_rich(self: typer.core.TyperOption, ctx: Any) -> str | None:
        if self.is_flag:
            return None
        return typed(self, ctx)

    option.display_type_rich = display_type_rich  # type: ignore[method-assign, assignment]
    option._aiorobo_flags_bare = True  # type: ignore[attr-defined]
