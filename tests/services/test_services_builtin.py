"""The services every node has: parameters, /parameter_events, /rosout, logger levels."""

from __future__ import annotations

import inspect
import logging
import time

import anyio
import pytest

from aiorobo import Node, ParameterError
from aiorobo.params import IntegerRange, ParameterType
from aiorobo.params._services import from_parameter_value, to_parameter_value
from interfaces.rcl_interfaces.msg import Log, LoggerLevel, ParameterEvent
from interfaces.rcl_interfaces.srv import (
    GetLoggerLevels,
    GetParameters,
    ListParameters,
    SetLoggerLevels,
)

pytestmark = pytest.mark.anyio


@pytest.mark.parametrize(
    ("value", "kind"),
    [
        (True, 1),
        (-5, 2),
        (2.5, 3),
        ("hi", 4),
        (b"\x00\xff", 5),
        ([True, False], 6),
        ([1, 2, 3], 7),
        ([0.5, 1.5], 8),
        (["a", "b"], 9),
        (None, 0),
    ],
)
def test_parameter_value_conversions_round_trip(value: object, kind: int) -> None:
    msg = to_parameter_value(value)
    assert msg.type == kind
    back = from_parameter_value(msg)
    assert back == value and type(back) is type(value)


async def test_parameter_services_driven_from_another_node() -> None:
    async with Node("talker", namespace="/robot1") as talker, Node("cli") as other:
        talker.declare_parameter("rate", 10, description="Hz", range=IntegerRange(1, 100))
        talker.declare_parameter("motor.kp", 0.5)
        talker.declare_parameter("name", "bot", read_only=True)
        remote = other.remote_parameters("/robot1/talker")

        listing = await remote.list(timeout=1)
        assert listing.names == ("motor.kp", "name", "rate", "use_sim_time")
        assert listing.prefixes == ("motor",)
        assert (await remote.list(["motor"], timeout=1)).names == ("motor.kp",)

        assert await remote.get("rate", timeout=1) == 10
        assert await remote.get_many(["motor.kp", "missing"], timeout=1) == {
            "motor.kp": 0.5,
            "missing": None,
        }
        with pytest.raises(ParameterError, match="not set or not declared"):
            await remote.get("missing", timeout=1)

        await remote.set("rate", 20, timeout=1)
        assert talker.get_parameter("rate") == 20
        with pytest.raises(ParameterError, match="outside the range"):
            await remote.set("rate", 500, timeout=1)
        results = await remote.set_many({"name": "other", "rate": 30}, timeout=1)
        assert [r.successful for r in results] == [False, True]
        assert "read-only" in results[0].reason
        atomic = await remote.set_atomically({"rate": 40, "name": "x"}, timeout=1)
        assert not atomic.successful and talker.get_parameter("rate") == 30

        (rate,) = await remote.describe(["rate"], timeout=1)
        assert rate.type is ParameterType.INTEGER and rate.description == "Hz"
        assert rate.integer_range == IntegerRange(1, 100)
        with pytest.raises(ParameterError, match="not declared"):
            await remote.describe(["missing"], timeout=1)
        types = await remote.types(["rate", "motor.kp", "missing"], timeout=1)
        assert types == [ParameterType.INTEGER, ParameterType.DOUBLE, ParameterType.NOT_SET]

        # the services are plain rcl_interfaces services too
        client = other.create_client(GetParameters, "/robot1/talker/get_parameters")
        response = await client.call(GetParameters.Request(names=["rate"]), timeout=1)
        assert response.values[0].type == 2 and response.values[0].integer_value == 30
        lister = other.create_client(ListParameters, "/robot1/talker/list_parameters")
        response = await lister.call(ListParameters.Request(depth=1), timeout=1)  # type: ignore[assignment]
        assert list(response.result.names) == ["name", "rate", "use_sim_time"]  # type: ignore[attr-defined]


async def test_parameter_events_are_published() -> None:
    async with Node("watcher") as watcher, Node("talker") as talker:
        events = watcher.create_subscription(ParameterEvent, "/parameter_events", qos=100)
        assert await events.wait_for_publishers(2, timeout=1)
        talker.declare_parameter("speed", 1.0)
        talker.set_parameter("speed", 2.0)
        with anyio.fail_after(1):
            new = await events.receive()
            changed = await events.receive()
        assert new.node == "/talker"
        assert [p.name for p in new.new_parameters] == ["speed"]
        assert new.new_parameters[0].value.double_value == 1.0
        assert changed.changed_parameters[0].value.double_value == 2.0
        assert not changed.new_parameters and not changed.deleted_parameters
        assert abs(changed.stamp.to_seconds() - time.time()) < 5


async def test_builtin_services_can_be_switched_off() -> None:
    node = Node("quiet", parameter_services=False)
    async with node:
        assert node.graph.service_names_and_types() == {}


async def test_rosout_receives_logger_calls() -> None:
    async with Node("listener") as listener, Node("talker", namespace="/ns") as talker:
        rosout = listener.create_subscription(Log, "/rosout", qos=100)
        assert await rosout.wait_for_publishers(2, timeout=1)
        frame = inspect.currentframe()
        assert frame is not None
        line = frame.f_lineno + 1
        talker.logger.info("hello %s", "world")
        talker.logger.debug("not shown: below the default INFO level")
        talker.logger.warning("careful")
        with anyio.fail_after(1):
            first = await rosout.receive()
            second = await rosout.receive()
        assert first.msg == "hello world" and first.level == Log.INFO
        assert first.name == "ns.talker"
        assert first.file == __file__ and first.function == "test_rosout_receives_logger_calls"
        assert first.line == line
        assert abs(first.stamp.to_seconds() - time.time()) < 5
        assert second.msg == "careful" and second.level == Log.WARN


async def test_logger_level_services_change_stdlib_levels() -> None:
    async with Node("target") as target, Node("tool") as tool:
        child = logging.getLogger("target.planner")
        assert target.logger.level == logging.INFO  # ROS's default severity while it runs
        setter = tool.create_client(SetLoggerLevels, "/target/set_logger_levels")
        getter = tool.create_client(GetLoggerLevels, "/target/get_logger_levels")
        request = SetLoggerLevels.Request(
            levels=[
                LoggerLevel(name="target.planner", level=LoggerLevel.LOG_LEVEL_DEBUG),
                LoggerLevel(name="target", level=33),
            ]
        )
        response = await setter.call(request, timeout=1)
        assert [r.successful for r in response.results] == [True, False]
        assert "not one of" in response.results[1].reason
        assert child.level == logging.DEBUG and child.isEnabledFor(logging.DEBUG)
        levels = await getter.call(
            GetLoggerLevels.Request(names=["target.planner", "target"]), timeout=1
        )
        assert [(lv.name, lv.level) for lv in levels.levels] == [
            ("target.planner", 10),
            ("target", 20),
        ]
        child.setLevel(logging.NOTSET)


async def test_rosout_handler_is_removed_when_the_node_closes() -> None:
    node = Node("brief")
    async with node:
        assert any(type(h).__name__ == "RosoutHandler" for h in node.logger.handlers)
    assert not any(type(h).__name__ == "RosoutHandler" for h in node.logger.handlers)
