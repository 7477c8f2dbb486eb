"""The pytest side of fault injection, run on sample suites with pytester: the ``faults``
fixture and the ``aiorobo_faults`` marker (a bad one is a usage error), the faults in a failing
test's report, and the flight recorder (a failing test writes a bag that rosbags and ``aiorobo
bag info`` read; a passing one writes nothing)."""

from __future__ import annotations

import re
import subprocess
import sys
from typing import Any

import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

pytest_plugins = ["pytester"]

SUITE = """
import pytest
from aiorobo import QoS, Reliability
from interfaces.std_msgs.msg import String

BEST_EFFORT = QoS(depth=100, reliability=Reliability.BEST_EFFORT)

@pytest.mark.anyio
@pytest.mark.parametrize("anyio_backend", ["asyncio"])
@pytest.mark.aiorobo_faults(topic="/scan", loss=1.0, seed=3)
async def test_lidar_goes_dark(make_node, virtual_clock, faults):
    async with make_node("lidar") as lidar, make_node("monitor") as monitor:
        pub = lidar.create_publisher(String, "/scan", qos=10)
        sub = monitor.create_subscription(String, "/scan", qos=BEST_EFFORT)
        for i in range(4):
            await pub.publish(String(data=f"scan {i}"))
        async with faults.partition({"/lidar"}, {"/monitor"}):
            await pub.publish(String(data="unseen"))
            assert sub.statistics().received == 4, sub.statistics()

@pytest.mark.anyio
@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_all_is_well(make_node, faults):
    async with make_node("lidar") as lidar, make_node("monitor") as monitor:
        pub = lidar.create_publisher(String, "/scan", qos=10)
        sub = monitor.create_subscription(String, "/scan", qos=10)
        await pub.publish(String(data="fine"))
        assert (await sub.receive()).data == "fine"

@pytest.mark.anyio
@pytest.mark.parametrize("anyio_backend", ["asyncio"])
@pytest.mark.aiorobo_faults(loss=0.5)
async def test_a_marker_without_a_scope(faults):
    pass
"""


def _run(pytester: pytest.Pytester, *args: str) -> pytest.RunResult:
    pytester.makeini("[pytest]\naddopts = -p no:cacheprovider\n")
    pytester.makepyfile(test_suite=SUITE)
    return pytester.runpytest_subprocess(*args, timeout=120)


def test_a_failing_test_shows_its_faults_and_writes_a_bag(pytester: pytest.Pytester) -> None:
    out = pytester.path / "flights"
    result = _run(pytester, "--aiorobo-record-failures", str(out))
    result.assert_outcomes(passed=1, failed=2)
    text = result.stdout.str()
    assert "aiorobo_faults takes exactly one of topic=, service=, node=" in text
    assert "aiorobo faults" in text
    assert "rules in force when the failure was raised: " in text
    assert "partition ['/lidar'] | ['/monitor']" in text
    assert "topic /scan loss=1 seed=3" in text
    bags = sorted(p.name for p in out.iterdir())
    # the failing tests, not the passing one
    assert bags == [
        "test_suite.py_test_a_marker_without_a_scope_asyncio",
        "test_suite.py_test_lidar_goes_dark_asyncio",
    ]
    bag = out / bags[1]
    shown = subprocess.run(
        [sys.executable, "-c", "from aiorobo.cli import main; main()", "bag", "info", str(bag)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    assert re.search(r"Messages:\s+12\n", shown), shown
    typestore = get_typestore(Stores.ROS2_JAZZY)
    seen: dict[str, list[str]] = {}
    with AnyReader([bag], default_typestore=typestore) as reader:
        for connection, _, raw in reader.messages():
            msg: Any = reader.deserialize(raw, connection.msgtype)
            seen.setdefault(connection.topic, []).append(msg.data)
    assert seen["/scan"] == ["scan 0", "scan 1", "scan 2", "scan 3", "unseen"]
    rule = "topic /scan loss=1 seed=3"
    assert seen["/aiorobo/faults"] == [
        f"applied {rule}",
        *(f"dropped /scan #{n} ({rule})" for n in range(1, 5)),
        "applied partition ['/lidar'] | ['/monitor']",
        "removed partition ['/lidar'] | ['/monitor']",
    ]
