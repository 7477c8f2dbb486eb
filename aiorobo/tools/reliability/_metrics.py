"""Process measurements for reliability runs: resident memory and live task counts."""

from __future__ import annotations

import gc
import os
from typing import Any

import sniffio

__all__ = ["rss_bytes", "settled_rss", "task_count"]

_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def rss_bytes() -> int:
    """This process's resident set size in bytes (from /proc; 0 where it is unavailable)."""
    try:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * _PAGE
    except (OSError, ValueError, IndexError):
        return 0


def settled_rss() -> int:
    """The resident set size after a full garbage collection."""
    gc.collect()
    return rss_bytes()


def _trio_tasks(task: Any) -> int:
    count = 1
    for nursery in task.child_nurseries:
        for child in nursery.child_tasks:
            count += _trio_tasks(child)
    return count


def task_count() -> int:
    """Tasks alive in the running event loop (asyncio's all_tasks, or trio's whole task tree)."""
    if sniffio.current_async_library() == "trio":
        import trio

        return _trio_tasks(trio.lowlevel.current_root_task())
    import asyncio

    return len(asyncio.all_tasks())
