"""The bag package's error, :class:`~aiorobo.BagError` (defined with every public error in
``aiorobo._errors``)."""

from __future__ import annotations

from aiorobo._errors import BagError

__all__ = ["BagError"]
