"""Node lifecycle, contexts, names, parameters, time, graph and handler failures."""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import textwrap

import anyio
import anyio.lowlevel
import pytest

import aiorobo
from aiorobo import Context, Node, ParameterError, QoS
from aiorobo._context import default_context
from aiorobo.graph import GraphEventKind
from aiorobo.testing import VirtualClock, wait_until
from tests.core._msgs import Count, Text

pytestmark = pytest.mark.anyio


async def test_names_namespace_and_remap() -> None:
    node = Node("talker", namespace="robot1", args=["--ros-args", "-r", "chatter:=talk"])
    assert node.fqn == "/robot1/talker"
    async with node:
        assert node.create_publisher(Text, "chatter").topic == "/robot1/talk"
        assert node.create_publisher(Text, "~/status").topic == "/robot1/talker/status"
        assert node.create_publisher(Text, "/abs").topic == "/abs"


async def test_node_name_and_namespace_overrides() -> None:
    node = Node("a", args=["--ros-args", "-r", "__node:=b", "-r", "__ns:=/ns"])
    assert node.fqn == "/ns/b"


def test_invalid_names_rejected() -> None:
    with pytest.raises(aiorobo.InvalidNameError):
        Node("1bad")
    with pytest.raises(aiorobo.InvalidNameError):
        Node("ok", namespace="/bad//ns")


async def test_endpoint_before_start_is_a_clear_error() -> None:
    node = Node("n")
    pub = node.create_publisher(Text, "t")  # declared: it comes up when the node starts
    with pytest.raises(aiorobo.NotStartedError, match="created before node /n started"):
        pub.publish_nowait(Text(data="early"))
    with pytest.raises(AttributeError):
        async with Node("m") as other:
            _ = other.create_publisher(Text, "t").no_such_attribute  # type: ignore[attr-defined]


async def test_node_binds_at_start_not_construction() -> None:
    node = Node("late")
    with pytest.raises(aiorobo.NotStartedError):
        _ = node.context
    async with node:
        assert node.context is default_context()
        assert "/late" in node.graph.node_names()


async def test_default_context_closes_with_last_node() -> None:
    async with Node("a"):
        ctx = default_context()
        async with Node("b"):
            pass
        assert not ctx.closed
    assert ctx.closed
    assert default_context() is not ctx


async def test_parameters_overrides_and_validation() -> None:
    node = Node(
        "p",
        args=["--ros-args", "-p", "speed:=2.5"],
        parameter_overrides={"name": "robo"},
    )
    assert node.declare_parameter("speed", 1.0, range=(0.0, 10.0)) == 2.5
    assert node.declare_parameter("name", "x") == "robo"
    assert node.declare_parameter("fixed", 3, read_only=True) == 3
    with pytest.raises(ParameterError, match="read"):
        node.set_parameter("fixed", 4)
    with pytest.raises(ParameterError):
        node.set_parameter("speed", 11.0)
    node.set_parameter("speed", 3.0)
    assert node.get_parameter("speed") == 3.0


async def test_parameter_changes_iterator() -> None:
    node = Node("p")
    node.declare_parameter("gain", 1)
    async with node:
        changes = node.parameters.changes()
        node.set_parameter("gain", 5)
        event = await anext(aiter(changes))
        assert ("gain", 5) in [(name, value) for name, value in event.changed]


async def test_rate_and_timer_on_virtual_clock() -> None:
    clock = VirtualClock()
    ticks: list[int] = []
    calls = 0

    async with Context(clock=clock) as ctx, Node("t", context=ctx) as node:

        def on_timer() -> None:
            nonlocal calls
            calls += 1

        timer = node.create_timer(0.5, on_timer)

        async def count() -> None:
            async for tick in node.rate(10.0):
                ticks.append(tick)
                if tick == 20:
                    break

        async with anyio.create_task_group() as tg:
            tg.start_soon(count)
            await clock.advance(2.0)
        assert ticks == list(range(21))  # ticks at 0, 0.1, ... 2.0 s
        assert calls == 4 and timer.missed == 0


async def test_rate_counts_missed_ticks() -> None:
    clock = VirtualClock()
    rate = aiorobo.Rate(clock, 10.0)
    it = aiter(rate)
    assert await anext(it) == 0
    clock.set_ns(clock.now_ns() + 350_000_000)  # the loop body overran by 3.5 periods
    async with anyio.create_task_group() as tg:

        async def step() -> None:
            assert await anext(it) == 1

        tg.start_soon(step)
        await clock.advance(0.1)
    assert rate.missed == 2  # slots at 0.1 and 0.2 s; the one at 0.3 s fires late, at once


async def test_sim_time_follows_clock_topic() -> None:
    from interfaces.builtin_interfaces.msg import Time
    from interfaces.rosgraph_msgs.msg import Clock as ClockMsg

    async with Node("sim", use_sim_time=True) as node, Node("clock_source") as source:
        pub = source.create_publisher(ClockMsg, "/clock", qos=QoS.clock())
        assert node.clock.now_ns() == 0
        await pub.publish(ClockMsg(clock=Time(sec=42, nanosec=5)))
        await wait_until(lambda: node.clock.now_ns() != 0)
        assert node.clock.now_ns() == 42_000_000_005


async def test_graph_queries_and_changes() -> None:
    async with Node("observer") as observer:
        changes = observer.graph.changes()
        async with Node("talker", namespace="/r") as talker:
            talker.create_publisher(Text, "chatter", qos=QoS.sensor_data())
            talker.create_subscription(Count, "count")
            graph = observer.graph
            assert graph.topic_names_and_types()["/r/chatter"] == ["aiorobo_test/msg/Text"]
            (info,) = graph.publishers("/r/chatter")
            assert info.node_fqn == "/r/talker" and info.qos == QoS.sensor_data()
            assert graph.count_subscribers("/r/count") == 1
            assert await graph.wait_for_publishers("/r/chatter", timeout=1)
            assert not await graph.wait_for_publishers("/nothing", timeout=0.01)
        kinds = []
        async for event in changes:
            kinds.append(event.kind)
            if event.kind is GraphEventKind.NODE_REMOVED:
                break
        assert GraphEventKind.NODE_ADDED in kinds and GraphEventKind.ENDPOINT_ADDED in kinds
        assert GraphEventKind.ENDPOINT_REMOVED in kinds


async def test_failing_handler_is_logged_and_others_keep_running(
    caplog: pytest.LogCaptureFixture,
) -> None:
    node = Node("robust")
    beats = 0

    @node.task()
    async def broken() -> None:
        raise RuntimeError("boom")

    @node.task()
    async def healthy() -> None:
        nonlocal beats
        while True:
            beats += 1
            await anyio.sleep(0.001)

    with caplog.at_level(logging.ERROR):
        async with node:
            await wait_until(
                lambda: beats > 3
                and any("broken" in r.getMessage() and "/robust" in r.getMessage()
                        for r in caplog.records)
            )  # fmt: skip
    assert beats > 3


async def test_on_error_raise_cancels_node_and_reraises() -> None:
    node = Node("strict", on_error="raise")

    @node.task()
    async def broken() -> None:
        await anyio.lowlevel.checkpoint()
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        async with node:
            await anyio.sleep_forever()


async def test_generic_subscription_gets_cdr_bytes() -> None:
    from interfaces.std_msgs.msg import String

    async with Node("n") as node:
        raw = node.create_generic_subscription("chatter")
        pub = node.create_publisher(String, "chatter")
        await pub.publish(String(data="hi"))
        msg = await raw.receive()
    assert msg.type_name == "std_msgs/msg/String"
    assert msg.data == bytes.fromhex("00010000 03000000 686900")


async def test_generic_subscription_after_publisher_and_iteration() -> None:
    from interfaces.std_msgs.msg import String

    async with Node("n") as node:
        pub = node.create_publisher(String, "chatter")
        raw = node.create_generic_subscription("chatter")  # a publisher exists already
        await pub.publish(String(data="hi"))
        msg = await anext(aiter(raw))
    assert msg.type_name == "std_msgs/msg/String"
    assert msg.data == bytes.fromhex("00010000 03000000 686900")


async def test_memory_cdr_round_trips_every_message() -> None:
    from interfaces.std_msgs.msg import String

    async with Context("memory+cdr") as ctx, Node("n", context=ctx) as node:
        pub = node.create_publisher(String, "t")
        sub = node.create_subscription(String, "t")
        sent = String(data="é")
        await pub.publish(sent)
        got = await sub.receive()
    assert got == sent and got is not sent


async def test_keep_last_memory_bounded_and_drops_exact() -> None:
    async with Node("mem") as node:
        pub = node.create_publisher(Text, "m")
        sub = node.create_subscription(Text, "m", qos=10)
        msg = Text(data="x")
        for _ in range(200_000):
            await pub.publish(msg)
        stats = sub.statistics()
    assert stats.received == 200_000 and stats.dropped == 199_990 and stats.queued == 10


def test_start_and_aclose_on_asyncio_for_notebooks() -> None:
    import asyncio

    async def main() -> None:
        node = await Node("nb").start()
        pub = node.create_publisher(Text, "t")
        sub = node.create_subscription(Text, "t")
        await pub.publish(Text(data="cell 2"))
        assert (await sub.receive()).data == "cell 2"
        await node.aclose()
        assert not node.running

    asyncio.run(main())


async def test_same_name_replaces_old_node() -> None:
    first = await_ctx = Node("dup")
    async with first, Node("dup") as second:
        assert not first.running and second.running
        assert await_ctx is first


def test_run_stops_cleanly_on_sigint(tmp_path: object) -> None:
    script = textwrap.dedent(
        """
        import aiorobo, anyio
        from aiorobo import Node
        node = Node("runner")

        @node.task()
        async def ready():
            print("ready", flush=True)
            await anyio.sleep_forever()

        aiorobo.run(node)
        print("stopped", flush=True)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=os.path.dirname(os.path.dirname(os.path.dirname(__file__))),
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=10)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert "stopped" in out


def test_run_ends_within_grace_period_naming_a_stuck_handler() -> None:
    script = textwrap.dedent(
        """
        import asyncio, aiorobo
        from aiorobo import Node
        node = Node("stubborn", grace_period=0.5)

        @node.task()
        async def ignores_cancellation():
            print("ready", flush=True)
            while True:
                try:
                    await asyncio.sleep(10)
                except asyncio.CancelledError:
                    pass

        aiorobo.run(node)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10)
    finally:
        proc.kill()
    assert proc.returncode == 3
    assert "ignores_cancellation" in err and "did not stop within the 0.5 s grace period" in err
