"""Reliability figures against their baselines, measured in the same run.

- soak offered load vs the measured capacity (memory and Zenoh, 3 s each);
- overload: the KEEP_LAST publisher's rate with a slow reader vs with a fast one, and the
  KEEP_ALL publisher's rate vs its reader's (backpressure: close to 1);
- fuzz: inputs per second of the mutation loops.

Run: python tests/benchmarks/bench_reliability.py
"""

from __future__ import annotations

import time

import anyio

from aiorobo.testing.zenoh_router import router_process, zenoh_options
from aiorobo.tools.reliability import fuzz_cdr, fuzz_msg_parser, run_overload, run_soak


def main() -> None:
    for transport in ("memory", "zenoh"):
        soak = run_soak(transport, duration=3.0)
        print(f"soak {transport}: offered/capacity {soak.offered_rate / soak.capacity:.3f}, "
              f"problems {soak.problems() or 'none'}")  # fmt: skip
    with router_process() as endpoint:
        for options in ({"transport": "memory"}, zenoh_options(endpoint)):
            for keep_all in (False, True):
                r = anyio.run(lambda o=options, k=keep_all: run_overload(o, keep_all=k))  # type: ignore[misc]
                if keep_all:
                    print(f"overload {r.transport} KEEP_ALL: publisher/reader rate "
                          f"{r.slow_reader_rate / max(r.reader_rate, 1):.2f}")  # fmt: skip
                else:
                    print(f"overload {r.transport} KEEP_LAST: slow/fast reader publisher rate "
                          f"{r.slow_reader_rate / r.fast_reader_rate:.2f}")  # fmt: skip
    for loop in (fuzz_cdr, fuzz_msg_parser):
        start = time.perf_counter()
        result = loop(5000)
        print(f"{result.line()}; {result.inputs / (time.perf_counter() - start):,.0f} inputs/s")


if __name__ == "__main__":
    main()
