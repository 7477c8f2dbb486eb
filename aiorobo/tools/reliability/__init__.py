"""Reliability runs with figures: soaks of mixed traffic, overload, fault injection, fuzzing.

``run_soak(transport, duration)``, ``run_overload(options, keep_all=...)``, ``run_faults()``,
``fuzz_cdr(n)``, ``fuzz_msg_parser(n)`` and ``run_report(duration)`` (all of them, as one
:class:`ReliabilityReport`). The command line: ``aiorobo reliability soak|report`` or
``python -m aiorobo.tools.reliability soak|report``.
"""

from __future__ import annotations

from aiorobo.tools.reliability.faults import FaultOutcome, run_faults
from aiorobo.tools.reliability.fuzz import FuzzResult, fuzz_cdr, fuzz_msg_parser
from aiorobo.tools.reliability.overload import OverloadResult, run_overload
from aiorobo.tools.reliability.report import ReliabilityReport, run_report, run_soaks
from aiorobo.tools.reliability.soak import SoakResult, run_soak

__all__ = [
    "FaultOutcome",
    "FuzzResult",
    "OverloadResult",
    "ReliabilityReport",
    "SoakResult",
    "fuzz_cdr",
    "fuzz_msg_parser",
    "run_faults",
    "run_overload",
    "run_report",
    "run_soak",
    "run_soaks",
]
