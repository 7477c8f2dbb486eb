"""Keeping large samples' memory warm: glibc's malloc tuned once, when a large sample passes.

Every large sample costs a fresh buffer at each end (the CDR bytes a publisher serializes, the
bytes a subscription copies out of Zenoh's receive buffer). With glibc's defaults a freed
megabyte often goes back to the kernel (the top of the heap is trimmed once more than twice the
dynamic mmap threshold is free there, or the block was mmapped in the first place), so the next
sample's buffer page-faults on every 4 KiB page while it is written: measured on a 2-core
machine, copying a 1 MB sample out of Zenoh took 0.14-0.2 ms with its pages warm and 1.2-1.8 ms
(about 220 faults) without. The first sample of :data:`LARGE_SAMPLE` bytes or more that a
process sends or receives over Zenoh calls :func:`keep_large_buffers`, which raises both
thresholds once: blocks up to :data:`MMAP_THRESHOLD` come from the heap, and up to
:data:`TRIM_THRESHOLD` of freed heap is kept for the next samples. Processes that only move
small samples are left as they are.

It does nothing where it cannot apply or where the user decided: not on glibc, when the
process's environment already sets malloc's tunables (``GLIBC_TUNABLES``,
``MALLOC_TRIM_THRESHOLD_``, ``MALLOC_MMAP_THRESHOLD_``), or when ``AIOROBO_MALLOC_TUNING=0``.
"""

from __future__ import annotations

import ctypes
import logging
import os

__all__ = ["LARGE_SAMPLE", "MMAP_THRESHOLD", "OPT_OUT", "TRIM_THRESHOLD", "keep_large_buffers"]

_log = logging.getLogger("aiorobo.transport.zenoh")

#: the sample size (bytes) from which a process tunes its allocator
LARGE_SAMPLE = 256 * 1024
#: blocks up to this size come from the heap (and are reused) instead of fresh mmaps
MMAP_THRESHOLD = 32 * 1024 * 1024
#: the most freed memory at the top of the heap that is kept rather than given back
TRIM_THRESHOLD = 64 * 1024 * 1024
#: the environment variable that turns the tuning off (``0``)
OPT_OUT = "AIOROBO_MALLOC_TUNING"
_USER_SETTINGS = ("GLIBC_TUNABLES", "MALLOC_TRIM_THRESHOLD_", "MALLOC_MMAP_THRESHOLD_")
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3

_done: list[bool] = []


def keep_large_buffers() -> bool:
    """Tune glibc's malloc for large samples, once per process; True if it was tuned (now or
    before)."""
    if _done:
        return _done[0]
    _done.append(_tune())
    return _done[0]


def _glibc() -> bool:
    try:
        return os.confstr("CS_GNU_LIBC_VERSION") is not None
    except (AttributeError, ValueError, OSError):  # not glibc, or not a POSIX system
        return False


def _tune() -> bool:
    if os.environ.get(OPT_OUT, "1").strip() == "0":
        return False
    if any(name in os.environ for name in _USER_SETTINGS):
        return False
    if not _glibc():
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the symbols already loaded: libc's
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    tuned = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(
        mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)
    )
    if not tuned:
        _log.debug("mallopt refused the large-sample thresholds")
    return tuned
