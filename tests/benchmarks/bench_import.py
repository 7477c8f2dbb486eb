"""Import time of aiorobo plus one interface module, and message construction/sealing costs.

Run: python tests/benchmarks/bench_import.py
Ratios are against baselines measured in the same run (bare interpreter start, plain pydantic
models of the same shape, an empty method call).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
import timeit


def _startup(code: str, runs: int = 7) -> float:
    samples = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True)
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def _per_call(fn: object, number: int = 100_000) -> float:
    return min(timeit.repeat(fn, number=number, repeat=5)) / number  # type: ignore[arg-type]


def main() -> None:
    bare = _startup("pass")
    with_pydantic = _startup("import pydantic, numpy")
    ours = _startup("import aiorobo; from interfaces.sensor_msgs.msg import Image; Image()")
    print(f"interpreter start:                  {bare * 1e3:7.1f} ms")
    print(f"import pydantic + numpy:            {with_pydantic * 1e3:7.1f} ms")
    print(f"import aiorobo + sensor_msgs Image: {ours * 1e3:7.1f} ms  (first Image() included)")
    print(f"  cost over pydantic + numpy:       {(ours - with_pydantic) * 1e3:7.1f} ms")

    import pydantic

    from interfaces.geometry_msgs.msg import Point, PoseStamped
    from interfaces.std_msgs.msg import String

    class PlainString(pydantic.BaseModel):
        data: str = ""

    class PlainPoint(pydantic.BaseModel):
        x: float = 0.0
        y: float = 0.0
        z: float = 0.0

    class Empty:
        def method(self) -> None:
            return None

    for label, ours_fn, base_fn in [
        ("String(data=...)", lambda: String(data="hi"), lambda: PlainString(data="hi")),
        (
            "Point(x, y, z)",
            lambda: Point(x=1.0, y=2.0, z=3.0),
            lambda: PlainPoint(x=1.0, y=2.0, z=3.0),
        ),
        ("PoseStamped()", PoseStamped, lambda: PlainPoint(x=1.0, y=2.0, z=3.0)),
    ]:
        ours_fn()
        base_fn()
        t, b = _per_call(ours_fn), _per_call(base_fn)
        print(
            f"{label:22s} {t * 1e6:6.2f} us   plain pydantic baseline"
            f" {b * 1e6:6.2f} us  x{t / b:.2f}"
        )

    sealed = PoseStamped()
    sealed._seal()
    empty = Empty()
    t, b = _per_call(sealed._seal, 1_000_000), _per_call(empty.method, 1_000_000)
    print(
        f"re-seal sealed message {t * 1e9:6.1f} ns   empty method call"
        f" {b * 1e9:6.1f} ns  x{t / b:.2f}"
    )
    fresh = [PoseStamped() for _ in range(20_000)]
    start = time.perf_counter()
    for msg in fresh:
        msg._seal()
    first = (time.perf_counter() - start) / len(fresh)
    print(f"first seal PoseStamped {first * 1e6:6.2f} us (7 nested messages)")
    values = {"data": "hi"}
    t = _per_call(lambda: String._construct_trusted(values))
    ratio = t / _per_call(lambda: String(data="hi"))
    print(f"String._construct_trusted {t * 1e6:6.2f} us   (String(data=...) x{ratio:.2f})")


if __name__ == "__main__":
    main()
