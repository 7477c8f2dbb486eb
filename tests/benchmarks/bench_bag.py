"""Recording throughput: 10,000 small messages/s and 30 MB/s of images, without drops.

Each case publishes at a fixed target rate for a few seconds into (a) a plain generic
subscription that only counts (the baseline: the cost of delivery alone) and (b) a bag
recorder (zstd chunks, flushed every second). It prints the sustained rates, the drops and
the recorder/baseline ratio. Run: python tests/benchmarks/bench_bag.py
"""

from __future__ import annotations

import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import anyio
import numpy as np

import aiorobo
from aiorobo import Node, QoS
from aiorobo.bag import read_raw, record
from interfaces.sensor_msgs.msg import Image
from interfaces.std_msgs.msg import String

SECONDS = 3.0
BATCH_PERIOD = 0.01


async def _pace(publish: Callable[[int], Any], rate: float) -> tuple[int, float]:
    """Publish at ``rate`` messages/s for SECONDS, in batches every BATCH_PERIOD."""
    start = time.perf_counter()
    sent = 0
    while (now := time.perf_counter() - start) < SECONDS:
        due = int(min(now + BATCH_PERIOD, SECONDS) * rate)
        while sent < due:
            await publish(sent)
            sent += 1
        await anyio.sleep(max(0.0, (sent / rate) - (time.perf_counter() - start)))
    return sent, time.perf_counter() - start


async def run_case(name: str, make: Callable[[int], Any], rate: float, out: Path) -> None:
    size = len(aiorobo.serialize(make(0)))
    results: dict[str, tuple[int, int, float]] = {}
    for mode in ("baseline", "recorder"):
        async with (
            aiorobo.Context() as ctx,
            Node("talker", context=ctx, parameter_services=False) as talker,
            Node("sink", context=ctx, parameter_services=False) as sink,
        ):
            pub = talker.create_publisher(type(make(0)), "data", qos=10)
            msgs = [make(i) for i in range(64)]

            async def publish(i: int, pub: Any = pub, msgs: list[Any] = msgs) -> None:
                await pub.publish(msgs[i % len(msgs)])

            if mode == "baseline":
                received = 0
                sub = sink.create_generic_subscription("data", qos=QoS(depth=1000))

                async def count(sub: Any = sub) -> None:
                    nonlocal received
                    async for _ in sub:
                        received += 1

                async with anyio.create_task_group() as tg:
                    tg.start_soon(count)
                    await pub.wait_for_subscribers(1, timeout=2)
                    sent, elapsed = await _pace(publish, rate)
                    await anyio.sleep(0.2)
                    tg.cancel_scope.cancel()
                results[mode] = (sent, received, elapsed)
            else:
                bag = out / name
                async with record(sink, ["data"], output=bag) as recorder:
                    await pub.wait_for_subscribers(1, timeout=2)
                    sent, elapsed = await _pace(publish, rate)
                    await anyio.sleep(0.2)
                written = sum(1 for _ in read_raw(bag))
                assert recorder.summary is not None
                results[mode] = (sent, written, elapsed)
    base_sent, base_got, base_t = results["baseline"]
    sent, got, elapsed = results["recorder"]
    print(
        f"{name}: {size} B messages, target {rate:,.0f}/s ({rate * size / 1e6:.1f} MB/s)\n"
        f"  baseline : {base_got / base_t:10,.0f} msg/s  {base_got * size / base_t / 1e6:6.1f}"
        f" MB/s  dropped {base_sent - base_got}\n"
        f"  recorder : {got / elapsed:10,.0f} msg/s  {got * size / elapsed / 1e6:6.1f} MB/s"
        f"  dropped {sent - got}\n"
        f"  ratio recorder/baseline: {(got / elapsed) / (base_got / base_t):.2f}"
    )


def _image(i: int) -> Image:
    data = np.random.default_rng(i).integers(0, 255, 640 * 480 * 3, dtype=np.uint8)
    return Image(height=480, width=640, encoding="rgb8", step=640 * 3, data=data)


async def main() -> None:
    out = Path(tempfile.mkdtemp(prefix="bench_bag_"))
    try:
        await run_case("small", lambda i: String(data=f"message number {i}"), 10_000, out)
        await run_case("images", _image, 33, out)  # 921,600 B each: ~30 MB/s
    finally:
        shutil.rmtree(out)


if __name__ == "__main__":
    anyio.run(main)
