"""The error of value and type texts, located inside the text (the line parser adds the file)."""

from __future__ import annotations

__all__ = ["ValueTextError"]


class ValueTextError(ValueError):
    """A value text is invalid; ``offset`` is where, counted from the start of the text."""

    def __init__(self, message: str, offset: int = 0) -> None:
        super().__init__(message)
        self.offset = offset
