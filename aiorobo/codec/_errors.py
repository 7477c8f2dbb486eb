"""The codec's own error: a message that cannot be serialized."""

from __future__ import annotations

from aiorobo._errors import AioroboError

__all__ = ["EncodeError"]


class EncodeError(AioroboError, ValueError):
    """A message holds a value that cannot be written as CDR (wrong type, out of range, too long).

    Validation on construction normally prevents this; it happens when validation was bypassed.
    ``field_path`` names the field (``"points[3].x"``).
    """

    def __init__(self, message: str, *, field_path: str = "") -> None:
        self.reason = message
        self.field_path = field_path
        where = f" field {field_path!r}" if field_path else ""
        super().__init__(f"cannot serialize{where}: {message}")
