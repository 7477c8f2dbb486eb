"""Determinism: the same traffic under the same seeded faults gives the same deliveries, in the
same order and at the same virtual times, every run; another seed gives other ones."""

from __future__ import annotations

import pytest

from aiorobo import Node, QoS, Reliability, WouldBlock
from aiorobo.testing import Faults, VirtualClock
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio
BEST_EFFORT = QoS(depth=1000, reliability=Reliability.BEST_EFFORT)


async def _run(seed: int) -> tuple[list[tuple[int, str]], int]:
    """(virtual arrival time, data) of every delivery, and the drops counted."""
    clock = VirtualClock()
    arrivals: list[tuple[int, str]] = []
    async with Faults(clock=clock, seed=seed) as faults:
        ctx = faults.context()
        async with ctx, Node("a", context=ctx) as a, Node("b", context=ctx) as b:
            pub = a.create_publisher(String, "/data", qos=1000)
            sub = b.create_subscription(String, "/data", qos=BEST_EFFORT)
            faults.topic("/data", loss=0.1, duplicate=0.1, delay=0.02, jitter=0.01)
            faults.topic("/data", reorder=3)
            for i in range(150):
                await pub.publish(String(data=str(i)))
                await clock.advance(0.005)
                while True:
                    try:
                        msg = sub.receive_nowait()
                    except WouldBlock:
                        break
                    arrivals.append((clock.now_ns(), msg.data))
            return arrivals, sub.statistics().dropped


async def test_the_same_seed_gives_identical_runs() -> None:
    first, dropped = await _run(seed=42)
    second, dropped_again = await _run(seed=42)
    assert first == second and dropped == dropped_again
    assert 0 < dropped < 150 and len(first) > 120
    data = [d for _, d in first]
    assert data != sorted(data, key=int)  # the faults did reorder
    other, _ = await _run(seed=43)
    assert other != first
