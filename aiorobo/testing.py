"""Public helpers for testing nodes: the :class:`VirtualClock` and waiting helpers."""

from __future__ import annotations

from aiorobo.clock import VirtualClock as VirtualClock

__all__ = ["VirtualClock"]
