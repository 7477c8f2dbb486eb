"""Replay of a bag on virtual time: every message at its recorded time, /clock driven, and the
same outputs in the same order on every run, in milliseconds of wall time."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import anyio
import pytest

import aiorobo
from aiorobo import Context, Node, QoS, Reliability
from aiorobo._wakeups import IN_FLIGHT
from aiorobo.bag import BagWriter
from aiorobo.testing import VirtualClock, replay
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.rosgraph_msgs.msg import Clock as ClockMessage
from interfaces.sensor_msgs.msg import Imu
from interfaces.std_msgs.msg import Float64

pytestmark = pytest.mark.anyio
NS = 1_000_000_000
START = 1_700_000_100 * NS
#: /clock as publishers send it (best effort), deep enough to keep every tick
BEST_EFFORT_1000 = QoS(depth=1000, reliability=Reliability.BEST_EFFORT)


def _bag(path: Path, seconds: float = 10.0, hz: float = 100.0) -> Path:
    writer = BagWriter(path, compression="none")
    key = writer.add_topic(
        "/imu",
        "sensor_msgs/msg/Imu",
        aiorobo.message_definition(Imu),
        type_hash=aiorobo.type_hash(Imu),
    )
    for n in range(int(seconds * hz)):
        msg = Imu()
        msg.linear_acceleration.x = float(n)
        stamp = START + round(n * NS / hz)
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, NS)
        writer.write(key, aiorobo.serialize(msg), stamp)
    writer.close()
    return path


async def _pipeline_outputs(bag: Path) -> tuple[list[tuple[int, float]], Any, list[int]]:
    """A two-node pipeline (filter -> monitor) fed by the replay; returns the monitor's
    (clock time, value) pairs and the replay summary."""
    clock = VirtualClock()
    outputs: list[tuple[int, float]] = []
    clock_stamps: list[int] = []
    async with (
        Context(clock=clock) as ctx,
        Node("filter", context=ctx) as stage,
        Node("monitor", context=ctx) as monitor,
    ):
        imu = stage.create_subscription(Imu, "/imu", qos=1000)
        out = stage.create_publisher(Float64, "/accel", qos=1000)
        accel = monitor.create_subscription(Float64, "/accel", qos=1000)
        sim = monitor.create_subscription(ClockMessage, "/clock", qos=BEST_EFFORT_1000)

        @stage.task()
        async def filtering() -> None:
            async for msg in imu:
                await out.publish(Float64(data=msg.linear_acceleration.x * 2))

        @monitor.task()
        async def watching() -> None:
            async for msg in accel:
                outputs.append((monitor.clock.now_ns(), msg.data))

        @monitor.task()
        async def following() -> None:
            async for tick in sim:
                clock_stamps.append(tick.clock.sec * NS + tick.clock.nanosec)

        summary = await replay(bag, ctx, clock=clock)
    return outputs, summary, clock_stamps


async def test_replay_on_virtual_time_is_complete_timed_and_deterministic(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "imu")
    first, summary, stamps = await _pipeline_outputs(bag)
    second, _, _ = await _pipeline_outputs(bag)
    assert summary.published == {"/imu": 1000}
    assert summary.duration == pytest.approx(9.99)
    assert [v for _, v in first] == [2.0 * n for n in range(1000)]  # all, in order
    assert first == second  # the same outputs at the same virtual times
    assert first[0][0] == START and first[-1][0] == START + 999 * NS // 100  # at recorded times
    assert stamps[:3] == [START, START + NS // 100, START + 2 * NS // 100]


async def test_replay_from_a_node_faster_than_recorded(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "imu", seconds=1.0, hz=10.0)
    clock = VirtualClock()
    async with Context(clock=clock) as ctx, Node("player", context=ctx) as node:
        sub = node.create_subscription(Imu, "/imu", qos=100)
        before = clock.now_ns()
        summary = await replay(bag, node, clock=clock, rate=10.0)
        assert sub.statistics().received == 10
        assert (clock.now_ns() - max(before, START)) == pytest.approx(0.09 * NS, abs=1000)
    assert summary.published == {"/imu": 10}


async def test_replay_waits_for_every_stage_without_drops(tmp_path: Path) -> None:
    """Tasks the test starts itself, two stages deep behind one-deep queues: each message goes
    through both stages at its recorded time, and none is dropped (as in a real-time run)."""
    bag = _bag(tmp_path / "imu", seconds=0.3, hz=1000.0)
    clock = VirtualClock()
    seen: list[tuple[int, float]] = []
    async with (
        Context(clock=clock) as ctx,
        Node("stages", context=ctx) as node,
        anyio.create_task_group() as tg,
    ):
        imu = node.create_subscription(Imu, "/imu", qos=1)
        first = node.create_publisher(Float64, "/first", qos=1)
        first_in = node.create_subscription(Float64, "/first", qos=1)
        second = node.create_publisher(Float64, "/second", qos=1)
        second_in = node.create_subscription(Float64, "/second", qos=1)

        async def stage_one() -> None:
            async for msg in imu:
                await first.publish(Float64(data=msg.linear_acceleration.x))

        async def stage_two() -> None:
            async for value in first_in:
                await second.publish(Float64(data=value.data + 0.5))

        async def monitor() -> None:
            async for value in second_in:
                seen.append((clock.now_ns(), value.data))

        for stage in (stage_one, stage_two, monitor):
            tg.start_soon(stage)
        await replay(bag, ctx, clock=clock)
        tg.cancel_scope.cancel()
    assert [v for _, v in seen] == [n + 0.5 for n in range(300)]
    assert [t for t, _ in seen] == [START + n * NS // 1000 for n in range(300)]
    assert imu.statistics().dropped == first_in.statistics().dropped == 0
    assert IN_FLIGHT.idle()  # every wake-up the runtime counted was taken


async def test_replay_waits_for_a_service_call_per_message(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "imu", seconds=0.05, hz=1000.0)
    clock = VirtualClock()
    answers: list[tuple[int, int]] = []
    async with (
        Context(clock=clock) as ctx,
        Node("server", context=ctx) as server,
        Node("caller", context=ctx) as caller,
    ):

        @server.service(AddTwoInts, "/add")
        async def add(request: AddTwoInts.Request) -> AddTwoInts.Response:
            return AddTwoInts.Response(sum=request.a + request.b)

        client = caller.create_client(AddTwoInts, "/add")
        imu = caller.create_subscription(Imu, "/imu", qos=1)

        @caller.task()
        async def calling() -> None:
            async for msg in imu:
                n = int(msg.linear_acceleration.x)
                reply = await client.call(AddTwoInts.Request(a=n, b=1000), timeout=30.0)
                answers.append((clock.now_ns(), reply.sum))

        await replay(bag, ctx, clock=clock)
    assert answers == [(START + n * NS // 1000, n + 1000) for n in range(50)]
    assert IN_FLIGHT.idle()


async def test_replay_of_a_missing_bag_or_a_bad_rate_fails_before_anything_starts(
    tmp_path: Path,
) -> None:
    """A typed error, and nothing left behind: no replay node in the graph, the clock where
    it was."""
    from aiorobo.bag import BagError

    clock = VirtualClock()
    async with Context(clock=clock) as ctx, Node("observer", context=ctx) as observer:
        before = clock.now_ns()
        with pytest.raises(BagError, match="nowhere"):
            await replay(tmp_path / "nowhere", ctx, clock=clock)
        with pytest.raises(ValueError, match="rate must be positive"):
            await replay(_bag(tmp_path / "imu", seconds=0.1), ctx, clock=clock, rate=0)
        assert "/bag_replay" not in observer.graph.node_names()
        assert clock.now_ns() == before
