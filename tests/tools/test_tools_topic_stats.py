"""hz / bw / delay statistics: exact values from synthetic times, then a live measurement on
the memory transport."""

from __future__ import annotations

import itertools
import math
from functools import partial

import anyio
import pytest

from aiorobo import Context, Node, get_interface
from aiorobo.tools.topic_stats import (
    BandwidthMeter,
    DelayMeter,
    RateMeter,
    make_meter,
    measure,
)

NS = 1_000_000_000
String = get_interface("std_msgs/msg/String")
PointStamped = get_interface("geometry_msgs/msg/PointStamped")


def test_rate_from_receive_times() -> None:
    meter = RateMeter(window=10)
    assert meter.summary() is None
    for t in (0.0, 0.1, 0.3, 0.4):  # periods 0.1, 0.2, 0.1
        meter.add(round(t * NS))
    summary = meter.summary()
    assert summary is not None
    assert summary.window == 3
    assert summary.rate_hz == pytest.approx(3 / 0.4)
    assert summary.min_s == pytest.approx(0.1)
    assert summary.max_s == pytest.approx(0.2)
    assert summary.std_dev_s == pytest.approx(math.sqrt(2 / 9) * 0.1)
    assert str(summary).startswith("average rate: 7.500\n\tmin: 0.100s max: 0.200s")


def test_rate_window_keeps_only_recent_periods() -> None:
    meter = RateMeter(window=2)
    for t in (0, 1, 1.5, 2.0):  # the last two periods are 0.5 s
        meter.add(round(t * NS))
    summary = meter.summary()
    assert summary is not None and summary.window == 2
    assert summary.rate_hz == pytest.approx(2.0)


def test_bandwidth_over_the_window_span() -> None:
    meter = BandwidthMeter(window=10)
    for i, size in enumerate((100, 200, 300)):
        meter.add(i * NS // 2, size)  # 0, 0.5, 1.0 s
    summary = meter.summary()
    assert summary is not None
    assert summary.bytes_per_s == pytest.approx(500.0)  # 500 bytes after the first, in 1 s
    assert (summary.min_size, summary.max_size, summary.mean_size) == (100, 300, 200.0)
    assert "500 B/s from 3 messages" in str(summary)


def test_delay_from_header_stamps() -> None:
    meter = DelayMeter()
    for stamp_s, receive_s in ((1.0, 1.1), (2.0, 2.3)):
        msg = PointStamped(header={"stamp": {"sec": int(stamp_s), "nanosec": 0}})
        meter.add(round(receive_s * NS), 0, msg)
    meter.add(5 * NS, 0, String(data="no header"))
    summary = meter.summary()
    assert summary is not None
    assert summary.mean_s == pytest.approx(0.2)
    assert (summary.min_s, summary.max_s) == (pytest.approx(0.1), pytest.approx(0.3))  # type: ignore[comparison-overlap]
    assert meter.without_header == 1 and meter.count == 3


@pytest.mark.anyio
@pytest.mark.parametrize("decoded", [False, True])
async def test_measure_counts_live_messages_on_memory(decoded: bool) -> None:
    ctx = Context(transport="memory")
    async with ctx, Node("pub", context=ctx) as talker, Node("cli", context=ctx) as cli:
        meters = {kind: make_meter(kind) for kind in ("hz", "bw")}
        msg_type = String if decoded else None
        async with anyio.create_task_group() as group:
            for meter in meters.values():
                # each meter reads a clock on which messages arrive every 2 ms exactly
                clock = itertools.count(start=0, step=2_000_000).__next__
                measure_it = partial(
                    measure, cli, "/chatter", meter, count=20, msg_type=msg_type, now_ns=clock
                )
                group.start_soon(measure_it)
            assert await cli.graph.wait_for_subscribers("/chatter", 2, timeout=5)
            pub = talker.create_publisher(String, "/chatter")
            assert await pub.wait_for_subscribers(2, timeout=5)
            for n in range(50):
                await pub.publish(String(data=f"m{n}"))
        assert meters["hz"].count == 20
        rate = meters["hz"].summary()
        assert rate is not None and rate.rate_hz == pytest.approx(500)  # type: ignore[union-attr]
        bw = meters["bw"].summary()
        # CDR: 4-byte header, uint32 length, "mN" and its NUL
        assert bw is not None and bw.min_size == 4 + 4 + 3  # type: ignore[union-attr]
        assert cli.graph.count_subscribers("/chatter") == 0  # closed when done
