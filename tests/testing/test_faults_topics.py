"""Injected topic faults on the memory transport under a VirtualClock: loss, delay, jitter,
duplication, reordering and a bandwidth cap, each with exact counts (the expected ones come
from the same seeded random streams the rules use)."""

from __future__ import annotations

import random
from collections.abc import AsyncIterator
from typing import Any

import anyio
import pytest

import aiorobo
from aiorobo import History, Node, QoS, Reliability
from aiorobo.testing import FaultError, Faults, VirtualClock
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio
BEST_EFFORT = QoS(depth=1000, reliability=Reliability.BEST_EFFORT)
RELIABLE = QoS(depth=1000)


class Rig:
    """A talker and a listener in one context of a fault plane on a virtual clock."""

    def __init__(self, faults: Faults, clock: VirtualClock, pub: Any, sub: Any) -> None:
        self.faults, self.clock, self.pub, self.sub = faults, clock, pub, sub

    async def send(self, n: int, start: int = 0) -> None:
        for i in range(start, start + n):
            await self.pub.publish(String(data=str(i)))

    def drain(self) -> list[int]:
        out = []
        while True:
            try:
                out.append(int(self.sub.receive_nowait().data))
            except aiorobo.WouldBlock:
                return out


async def _rig(qos: QoS = BEST_EFFORT, seed: int = 0) -> AsyncIterator[Rig]:
    clock = VirtualClock()
    async with Faults(clock=clock, seed=seed) as faults:
        ctx = faults.context()
        async with ctx, Node("talker", context=ctx) as a, Node("listener", context=ctx) as b:
            pub = a.create_publisher(String, "/chatter", qos=1000)
            sub = b.create_subscription(String, "/chatter", qos=qos)
            yield Rig(faults, clock, pub, sub)


@pytest.fixture
async def rig() -> AsyncIterator[Rig]:
    async for r in _rig():
        yield r


@pytest.fixture
async def reliable_rig() -> AsyncIterator[Rig]:
    async for r in _rig(RELIABLE):
        yield r


def _draws(seed: int, n: int) -> list[float]:
    rng = random.Random(seed)
    return [rng.random() for _ in range(n)]


async def test_no_rule_delivers_everything_and_counts_nothing(rig: Rig) -> None:
    await rig.send(50)
    assert rig.drain() == list(range(50))
    assert rig.sub.statistics().dropped == 0


async def test_loss_drops_the_seeded_samples_and_counts_them_as_dropped(rig: Rig) -> None:
    rule = rig.faults.topic("/chatter", loss=0.3, seed=11)
    await rig.send(200)
    expected = [i for i, r in enumerate(_draws(11, 200)) if not r < 0.3]
    assert rig.drain() == expected
    assert rig.sub.statistics().dropped == 200 - len(expected) == rule.stats.dropped
    rule.remove()
    await rig.send(10, 200)
    assert rig.drain() == list(range(200, 210))


async def test_loss_spares_reliable_subscriptions_unless_forced(reliable_rig: Rig) -> None:
    rig = reliable_rig
    with rig.faults.topic("/chatter", loss=0.5, seed=3) as spared:
        await rig.send(40)
    assert rig.drain() == list(range(40))
    lost = sum(r < 0.5 for r in _draws(3, 40))
    assert spared.stats.spared_reliable == lost and spared.stats.dropped == 0
    with rig.faults.topic("/chatter", loss=0.5, force=True, seed=3) as broken:
        await rig.send(40)
    assert len(rig.drain()) == 40 - lost
    assert rig.sub.statistics().dropped == lost == broken.stats.dropped


async def test_ten_seconds_of_latency_pass_on_the_virtual_clock(rig: Rig) -> None:
    async with rig.faults.topic("/chatter", delay=10.0):
        await rig.send(3)
        await rig.clock.advance(9.999)
        assert rig.drain() == []
        await rig.clock.advance(0.001)
        assert rig.drain() == [0, 1, 2]


async def test_jitter_delivers_in_the_order_of_the_seeded_delays(rig: Rig) -> None:
    rig.faults.topic("/chatter", delay=0.05, jitter=0.02, seed=5)
    await rig.send(30)
    rng = random.Random(5)
    due = [max(0, round(rng.gauss(0.05, 0.02) * 1e9)) for _ in range(30)]
    await rig.clock.advance(1.0)
    assert rig.drain() == sorted(range(30), key=lambda i: (due[i], i))


async def test_duplication_delivers_the_seeded_samples_twice(rig: Rig) -> None:
    rule = rig.faults.topic("/chatter", duplicate=0.25, seed=9)
    await rig.send(100)
    expected: list[int] = []
    for i, r in enumerate(_draws(9, 100)):
        expected += [i, i] if r < 0.25 else [i]
    assert rig.drain() == expected
    assert rule.stats.duplicated == len(expected) - 100


async def test_reordering_shuffles_within_each_window(rig: Rig) -> None:
    rule = rig.faults.topic("/chatter", reorder=4, reorder_hold=0.5, seed=2)
    await rig.send(10)
    rng = random.Random(2)
    expected: list[int] = []
    for block in ([0, 1, 2, 3], [4, 5, 6, 7]):
        rng.shuffle(block)
        expected += block
    assert rig.drain() == expected
    assert rule.stats.reordered == sum(a != b for a, b in zip(expected, range(8), strict=True))
    await rig.clock.advance(0.49)
    assert rig.drain() == []  # the last two wait for a full window, or the hold time
    await rig.clock.advance(0.01)
    assert rig.drain() == [8, 9]


async def test_bandwidth_cap_queues_samples_behind_each_other(rig: Rig) -> None:
    size = len(aiorobo.serialize(String(data="0")))
    rig.faults.topic("/chatter", bandwidth=size * 10)  # ten samples per second
    await rig.send(5)
    got: list[int] = []
    for _ in range(5):
        await rig.clock.advance(0.1)
        got.append(len(rig.drain()))
    assert got == [1, 1, 1, 1, 1]


async def _read(rig: Rig, got: list[int], count: int) -> None:
    async for msg in rig.sub:
        got.append(int(msg.data))
        if len(got) == count:
            return


async def test_keep_all_backpressure_applies_each_rule_once_per_sample() -> None:
    async for rig in _rig(QoS(depth=2, history=History.KEEP_ALL)):
        rule = rig.faults.topic("/chatter", duplicate=0.0)  # in force, changes nothing
        got: list[int] = []
        async with anyio.create_task_group() as tg:
            tg.start_soon(_read, rig, got, 6)
            await rig.send(6)  # the queue holds 2: the publisher waits for room
        assert got == list(range(6))
        assert rule.stats.seen == 6 and rig.sub.statistics().dropped == 0


async def test_a_node_rule_covers_what_the_node_publishes(rig: Rig) -> None:
    rig.faults.node("/someone_else", loss=1.0)
    await rig.send(5)
    assert rig.drain() == [0, 1, 2, 3, 4]
    rig.faults.node("/talker", loss=1.0)
    await rig.send(5)
    assert rig.drain() == [] and rig.sub.statistics().dropped == 5


async def test_glob_patterns_and_timed_rules(rig: Rig) -> None:
    rig.faults.topic("/chat*", loss=1.0).lasting(2.0)
    await rig.send(3)
    await rig.clock.advance(2.0)
    await rig.send(3, 3)
    assert rig.drain() == [3, 4, 5]
    assert rig.faults.rules == []
    assert "applied topic /chat* loss=1" in rig.faults.report()


async def test_bad_rules_are_refused_with_a_clear_error(rig: Rig) -> None:
    with pytest.raises(FaultError, match="probability"):
        rig.faults.topic("/chatter", loss=1.5)
    with pytest.raises(FaultError, match="seconds"):
        rig.faults.topic("/chatter", delay=-1)
    with pytest.raises(FaultError, match="unknown fault option"):
        rig.faults.topic("/chatter", lost=0.1)
    with pytest.raises(FaultError, match="each side"):
        rig.faults.partition(set(), {"/listener"})
    with pytest.raises(FaultError, match="both sides"):
        rig.faults.partition({"/a"}, {"/a"})
    assert isinstance(FaultError("x"), aiorobo.AioroboError)
    await rig.send(2)
    assert rig.drain() == [0, 1]  # nothing else was lost


async def test_delays_need_the_plane_to_run() -> None:
    faults = Faults(clock=VirtualClock())
    with pytest.raises(FaultError, match="async with faults"):
        faults.topic("/x", delay=1.0)
    await anyio.lowlevel.checkpoint()


async def test_delay_of_the_real_clock_is_real_time() -> None:
    async with Faults() as faults:
        ctx = faults.context()
        async with ctx, Node("a", context=ctx) as a:
            pub = a.create_publisher(String, "/x", qos=10)
            sub = a.create_subscription(String, "/x", qos=10)
            faults.topic("/x", delay=0.05)
            await pub.publish(String(data="late"))
            with anyio.fail_after(10):
                assert (await sub.receive()).data == "late"
    assert sub.statistics().received == 1
