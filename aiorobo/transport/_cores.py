"""Sharing the cores with other threads and processes while a loop busy-polls.

A busy-polling loop (a transport's ``busy_poll`` option) looks for the next sample between its
other work instead of sleeping until a thread wakes it. On a machine with few cores the sample
it waits for needs the peer, a router or the middleware's own threads to run, so between two
looks the loop calls :func:`yield_core` (measured on 2 cores over Zenoh: a round trip of 3-4 ms
with a pure spin, about 0.6 ms with it).
"""

from __future__ import annotations

import os

__all__ = ["yield_core"]


def yield_core() -> None:
    """Let the other runnable threads and processes of this core run first."""
    sched_yield = getattr(os, "sched_yield", None)
    if sched_yield is not None:
        sched_yield()
