"""aiorobo's DDS transport against real ROS 2 Jazzy (rclpy, rmw_cyclonedds_cpp, ros2 CLI), both
ways: topics, services, the graph as each side sees the other. Skipped, saying why, where the
ROS 2 build is absent (see live_ros2.py)."""

from __future__ import annotations

import re
from pathlib import Path

from tests.live.live_ros2 import aiorobo_command, run_isolated

HERE = Path(__file__).parent
AIOROBO = HERE / "aiorobo_side.py"
ROS = HERE / "ros_side.py"


def _ros(role: str) -> str:
    return f"python3 {ROS} {role}"


def _lines(result: object, prefix: str) -> list[str]:
    out = getattr(result, "stdout", "")
    return [line for line in out.splitlines() if line.startswith(prefix)]


def test_ros2_topic_pub_reaches_an_aiorobo_listener() -> None:
    result = run_isolated(
        "ros2 topic pub -r 20 /chatter std_msgs/msg/String '{data: from_ros}' > /dev/null & "
        + aiorobo_command(AIOROBO, "listener")
    )
    assert _lines(result, "GOT") == ["GOT from_ros"] * 3, result.stdout + result.stderr
    (who,) = _lines(result, "PUBLISHER_NODE")
    assert re.fullmatch(r"PUBLISHER_NODE /_ros2cli_\d+ RIHS01_df668c74\w+", who), who


def test_rclpy_listener_and_ros2_cli_see_an_aiorobo_talker() -> None:
    result = run_isolated(
        aiorobo_command(AIOROBO, "talker") + " & sleep 2; "
        f"{_ros('listener')}; "
        "ros2 topic list --no-daemon -t; "
        "ros2 topic info -v --no-daemon /chatter; "
        f"{_ros('nodes')}"
    )
    out = result.stdout
    got = _lines(result, "GOT")
    assert len(got) == 3 and all(re.fullmatch(r"GOT aiorobo \d+", g) for g in got), out
    assert "/chatter [std_msgs/msg/String]" in out
    assert "/rosout [rcl_interfaces/msg/Log]" in out
    assert "Node name: aiorobo_talker" in out and "Node namespace: /" in out, out
    assert "Endpoint type: PUBLISHER" in out
    (nodes,) = _lines(result, "NODES")
    assert "'/aiorobo_talker'" in nodes, nodes


def test_rclpy_server_answers_an_aiorobo_client() -> None:
    result = run_isolated(f"{_ros('server')} & " + aiorobo_command(AIOROBO, "client"))
    assert _lines(result, "SUM") == ["SUM 5"], result.stdout + result.stderr
    assert _lines(result, "SERVED") == ["SERVED 2 3"]


def test_aiorobo_server_answers_an_rclpy_client() -> None:
    result = run_isolated(aiorobo_command(AIOROBO, "server") + f" & {_ros('client')}")
    assert _lines(result, "SUM") == ["SUM 42"], result.stdout + result.stderr
    assert _lines(result, "SERVED") == ["SERVED 40 2"]


def test_rclpy_action_server_runs_an_aiorobo_goal() -> None:
    result = run_isolated(f"{_ros('action_server')} & " + aiorobo_command(AIOROBO, "action_client"))
    assert _lines(result, "RESULT") == ["RESULT [0, 1, 1, 2, 3, 5, 8]"], (
        result.stdout + result.stderr
    )
    assert _lines(result, "FEEDBACK") == ["FEEDBACK True"]
    assert _lines(result, "EXECUTED") == ["EXECUTED 6"]


def test_aiorobo_action_server_runs_an_rclpy_goal() -> None:
    result = run_isolated(aiorobo_command(AIOROBO, "action_server") + f" & {_ros('action_client')}")
    assert _lines(result, "ACCEPTED") == ["ACCEPTED True"], result.stdout + result.stderr
    assert _lines(result, "RESULT") == ["RESULT [0, 1, 1, 2, 3, 5, 8]"]
    assert _lines(result, "FEEDBACK") == ["FEEDBACK True"]
