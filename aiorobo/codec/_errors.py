"""The codec's error, :class:`~aiorobo.EncodeError` (defined with every public error in
``aiorobo._errors``)."""

from __future__ import annotations

from aiorobo._errors import EncodeError

__all__ = ["EncodeError"]
