"""Errors of the bag package."""

from __future__ import annotations

from aiorobo._errors import AioroboError

__all__ = ["BagError"]


class BagError(AioroboError):
    """A bag cannot be written, opened or read (the message says why and what to do)."""
