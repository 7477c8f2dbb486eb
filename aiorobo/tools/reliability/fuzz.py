"""Mutation loops over real samples: the CDR decoder and the ``.msg`` parser.

Each input is a real sample (a serialized message, a shipped ``.msg`` file) with a few random
mutations: bit flips, cuts, extensions, bytes set to edge values, and lengths forged huge.
The promise: only typed aiorobo errors, no hang (the slowest input is timed), no unbounded
allocation (tracemalloc's peak over the whole loop is reported).
"""

from __future__ import annotations

import dataclasses
import random
import struct
import time
import tracemalloc
from pathlib import Path
from typing import Any

from aiorobo import AioroboError

__all__ = ["FuzzResult", "fuzz_cdr", "fuzz_msg_parser"]

#: messages whose samples the CDR loop mutates (strings, sequences, arrays, nesting)
CDR_TYPES = (
    "std_msgs/msg/String",
    "sensor_msgs/msg/JointState",
    "sensor_msgs/msg/Image",
    "geometry_msgs/msg/PoseArray",
    "diagnostic_msgs/msg/DiagnosticArray",
    "nav_msgs/msg/Path",
)
_EDGE = (0, 1, 0x7F, 0x80, 0xFF)


@dataclasses.dataclass
class FuzzResult:
    """What one loop tried and what came out."""

    target: str
    inputs: int = 0
    accepted: int = 0
    typed_errors: int = 0
    untyped: list[str] = dataclasses.field(default_factory=list)
    peak_bytes: int = 0
    slowest: float = 0.0

    def line(self) -> str:
        """The figures, as one line."""
        return (
            f"fuzz {self.target:<10} {self.inputs:>7,} inputs: {self.accepted:,} accepted, "
            f"{self.typed_errors:,} typed errors, {len(self.untyped)} untyped; peak "
            f"{self.peak_bytes / 1e6:.1f} MB, slowest {self.slowest * 1e3:.1f} ms"
        )


def _mutate(rng: random.Random, sample: bytes) -> bytes:
    data = bytearray(sample)
    for _ in range(rng.randint(1, 4)):
        action = rng.choice(("flip", "cut", "extend", "edge", "huge"))
        at = rng.randrange(len(data)) if data else 0
        if action == "flip" and data:
            data[at] ^= 1 << rng.randrange(8)
        elif action == "cut":
            del data[at:]
        elif action == "extend":
            data[at:at] = rng.randbytes(rng.randint(1, 8))
        elif action == "edge" and data:
            data[at] = rng.choice(_EDGE)
        elif action == "huge" and len(data) >= at + 4:
            data[at : at + 4] = struct.pack("<I", rng.choice((0x7FFFFFFF, 0xFFFFFFFF, 1 << 24)))
    return bytes(data)


def _loop(target: str, samples: list[tuple[Any, Any]], n: int, seed: int, run: Any) -> FuzzResult:
    rng = random.Random(seed)
    result = FuzzResult(target)
    tracemalloc.start()
    try:
        for i in range(n):
            sample, extra = samples[i % len(samples)]
            mutated = _mutate(rng, sample)
            start = time.perf_counter()
            try:
                run(mutated, extra)
                result.accepted += 1
            except AioroboError:
                result.typed_errors += 1
            except Exception as exc:  # the bug this loop looks for
                result.untyped.append(f"{type(exc).__name__}: {exc} on {mutated[:40]!r}")
            result.slowest = max(result.slowest, time.perf_counter() - start)
            result.inputs += 1
        result.peak_bytes = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return result


def _cdr_samples() -> list[tuple[Any, Any]]:
    import numpy as np

    from aiorobo import get_interface
    from aiorobo.codec import serialize

    samples = []
    for name in CDR_TYPES:
        cls = get_interface(name)
        samples.append((serialize(cls()), cls))
    joint = get_interface("sensor_msgs/msg/JointState")
    filled = joint(name=["a", "bc"], position=np.arange(3.0), velocity=[1.0], effort=[])
    samples.append((serialize(filled), joint))
    string = get_interface("std_msgs/msg/String")
    samples.append((serialize(string(data="hello world")), string))
    return samples


def fuzz_cdr(n: int = 2000, seed: int = 1) -> FuzzResult:
    """Decode ``n`` mutated samples of :data:`CDR_TYPES`."""
    from aiorobo.codec import deserialize

    return _loop("cdr", _cdr_samples(), n, seed, lambda data, cls: deserialize(data, cls))


def _msg_samples() -> list[tuple[Any, Any]]:
    import interfaces

    root = Path(interfaces.__file__).parent
    files = sorted(root.glob("*/msg/*.msg"))[:60]
    return [(f.read_bytes(), f"{f.parent.parent.name}/msg/{f.stem}") for f in files]


def fuzz_msg_parser(n: int = 2000, seed: int = 1) -> FuzzResult:
    """Parse ``n`` mutated shipped ``.msg`` files (bytes that are not UTF-8 are decoded with
    replacement characters, as a loader reading them as text would)."""
    from aiorobo.idl import parse_message

    def parse(data: bytes, name: str) -> None:
        parse_message(data.decode("utf-8", "replace"), name)

    return _loop("msg parser", _msg_samples(), n, seed, parse)
