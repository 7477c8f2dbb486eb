"""The reliability report: soaks, overloads, faults and fuzzing, printed by one command
(``aiorobo reliability report`` or ``python -m aiorobo.tools.reliability report``)."""

from __future__ import annotations

import dataclasses
from typing import Any

import anyio

from aiorobo.tools.reliability.faults import FaultOutcome, run_faults
from aiorobo.tools.reliability.fuzz import FuzzResult, fuzz_cdr, fuzz_msg_parser
from aiorobo.tools.reliability.overload import OverloadResult, run_overload
from aiorobo.tools.reliability.soak import SoakResult, router_process, run_soak, zenoh_options

__all__ = ["ReliabilityReport", "run_report", "run_soaks"]


@dataclasses.dataclass
class ReliabilityReport:
    """Everything one run measured."""

    soaks: list[SoakResult] = dataclasses.field(default_factory=list)
    overloads: list[OverloadResult] = dataclasses.field(default_factory=list)
    faults: list[FaultOutcome] = dataclasses.field(default_factory=list)
    fuzz: list[FuzzResult] = dataclasses.field(default_factory=list)

    def problems(self) -> list[str]:
        """Every broken promise, across all parts."""
        found = [p for s in self.soaks for p in s.problems()]
        found += [p for o in self.overloads for p in o.problems()]
        found += [f"{f.name}: {f.detail}" for f in self.faults if not f.survived]
        found += [f"fuzz {f.target}: {u}" for f in self.fuzz for u in f.untyped[:3]]
        return found

    def lines(self) -> list[str]:
        """The report, as text."""
        out: list[str] = []
        for soak in self.soaks:
            out += soak.lines()
        out += [o.line() for o in self.overloads]
        if self.faults:
            survived = sum(f.survived for f in self.faults)
            out.append(f"faults injected {len(self.faults)}, survived {survived}:")
            out += [
                f"  {'ok  ' if f.survived else 'FAIL'} {f.name}: {f.detail}" for f in self.faults
            ]
        out += [f.line() for f in self.fuzz]
        peaks = [s.peak_rss for s in self.soaks]
        if peaks:
            out.append(f"peak RSS of any soak process: {max(peaks) / 1e6:.1f} MB")
        problems = self.problems()
        out.append("result: " + ("all checks passed" if not problems else "; ".join(problems)))
        return out


def run_soaks(duration: float, transports: list[str]) -> ReliabilityReport:
    """Only the soaks, ``duration`` s each."""
    return ReliabilityReport(soaks=[run_soak(t, duration) for t in transports])


async def _overloads(options: dict[str, Any]) -> list[OverloadResult]:
    return [await run_overload(options, keep_all=k, seconds=1.0) for k in (True, False)]


def run_report(duration: float = 4.0, fuzz_inputs: int = 5000) -> ReliabilityReport:
    """Soaks of ``duration`` s (memory and Zenoh), overloads, every fault, and fuzzing."""
    report = run_soaks(duration, ["memory", "zenoh"])
    report.overloads += anyio.run(_overloads, {"transport": "memory"})
    with router_process() as endpoint:
        report.overloads += anyio.run(_overloads, zenoh_options(endpoint))
    report.faults = anyio.run(run_faults)
    report.fuzz = [fuzz_cdr(fuzz_inputs), fuzz_msg_parser(fuzz_inputs)]
    return report
