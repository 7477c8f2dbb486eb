"""Every introspection command as a subprocess against sample nodes in other processes, over
Zenoh through a loopback router: output and exit codes."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from aiorobo.testing.processes import free_port
from tests.cli.cli_helpers import SAMPLES, ZenohGraph, run_cli, run_many, start, stop

FIB = "action_tutorials_interfaces/action/Fibonacci"
ADD = "example_interfaces/srv/AddTwoInts"

READ_ONLY = {
    "topic_list": ["topic", "list", "-t"],
    "topic_list_all": ["topic", "list", "-a"],
    "node_list": ["node", "list"],
    "node_info": ["node", "info", "/servers"],
    "topic_info": ["topic", "info", "/chatter", "-v"],
    "topic_type": ["topic", "type", "/chatter"],
    "topic_find": ["topic", "find", "std_msgs/msg/String"],
    "echo_once": ["topic", "echo", "/chatter", "--once"],
    "echo_field": ["topic", "echo", "/chatter", "--field", "data", "--count", "2"],
    "echo_json": ["topic", "echo", "/point", "--json", "--once"],
    "echo_csv": ["topic", "echo", "/point", "--csv", "--once"],
    "hz": ["topic", "hz", "/chatter", "--count", "15"],
    "bw": ["topic", "bw", "/chatter", "--count", "5"],
    "delay": ["topic", "delay", "/point", "--count", "5"],
    "service_list": ["service", "list", "-t"],
    "service_type": ["service", "type", "/add_two_ints"],
    "service_find": ["service", "find", ADD],
    "call": ["service", "call", "/add_two_ints", ADD, "{a: 2, b: 3}"],
    "action_list": ["action", "list", "-t"],
    "action_info": ["action", "info", "/fibonacci"],
    "send_goal": ["action", "send_goal", "/fibonacci", FIB, "{order: 5}", "--feedback"],
    "param_list": ["param", "list", "/servers"],
    "param_get": ["param", "get", "/servers", "gain"],
    "param_describe": ["param", "describe", "/servers", "gain"],
    "param_dump": ["param", "dump", "/servers"],
    "graph_dot": ["graph"],
    "graph_mermaid": ["graph", "--format", "mermaid"],
    "unknown_topic": ["topic", "info", "/nope"],
    "unknown_node": ["node", "info", "/nope"],
    "echo_timeout": ["topic", "echo", "/nothing", "std_msgs/msg/String", "--timeout", "0.5"],
    "bad_request": ["service", "call", "/add_two_ints", ADD, "{a: x}"],
}


@pytest.fixture(scope="module")
def results(zenoh_graph: ZenohGraph) -> dict[str, subprocess.CompletedProcess[str]]:
    return run_many(READ_ONLY, zenoh_graph.env)  # type: ignore[arg-type]


def ok(results: dict[str, subprocess.CompletedProcess[str]], name: str) -> str:
    result = results[name]
    assert result.returncode == 0, (name, result.stdout, result.stderr)
    return result.stdout


def test_topic_list_info_type_find(results: dict[str, subprocess.CompletedProcess[str]]) -> None:
    listing = ok(results, "topic_list").splitlines()
    assert "/chatter [std_msgs/msg/String]" in listing
    assert "/point [geometry_msgs/msg/PointStamped]" in listing
    assert not any("/_action/" in line for line in listing)
    assert "/fibonacci/_action/feedback" in ok(results, "topic_list_all").split()
    info = ok(results, "topic_info")
    assert info.startswith("Type: std_msgs/msg/String\nPublisher count: 1\n")
    assert "Node name: talker" in info and "Reliability: RELIABLE" in info
    assert "History (Depth): KEEP_LAST (10)" in info
    assert ok(results, "topic_type") == "std_msgs/msg/String\n"
    found = ok(results, "topic_find").split()  # (other commands' topics may show up too)
    assert "/chatter" in found and "/point" not in found


def test_node_list_and_info(results: dict[str, subprocess.CompletedProcess[str]]) -> None:
    nodes = ok(results, "node_list").split()
    assert {"/servers", "/talker"} <= set(nodes)
    assert not any(name.startswith("/_aiorobo_cli") for name in nodes)
    info = ok(results, "node_info")
    assert info.startswith("/servers\n  Subscribers:\n")
    assert "    /point: geometry_msgs/msg/PointStamped" in info
    assert "    /add_two_ints: example_interfaces/srv/AddTwoInts" in info
    assert f"  Action Servers:\n    /fibonacci: {FIB}" in info


def test_echo_formats(results: dict[str, subprocess.CompletedProcess[str]]) -> None:
    assert re.fullmatch(r"data: Hello \d+\n---\n", ok(results, "echo_once"))
    fields = ok(results, "echo_field").split("---\n")
    assert len(fields) == 3 and all(re.fullmatch(r"Hello \d+\n", f) for f in fields[:2])
    point = json.loads(ok(results, "echo_json"))
    assert point["header"]["frame_id"] == "map" and point["point"] == {"x": 0.0, "y": 0.0, "z": 0.0}
    row = ok(results, "echo_csv").strip().split(",")
    assert row[2:] == ["map", "0.0", "0.0", "0.0"] and int(row[0]) > 1_600_000_000


def test_statistics(results: dict[str, subprocess.CompletedProcess[str]]) -> None:
    hz = ok(results, "hz")
    assert "summary: 15 messages" in hz
    rate = float(re.search(r"average rate: ([\d.]+)", hz).group(1))  # type: ignore[union-attr]
    assert 10 < rate < 40  # published at 20 Hz
    assert re.search(r"std dev: [\d.]+s window: 14", hz)
    bw = ok(results, "bw")
    assert re.search(r"/s from 5 messages\n\tMessage size mean: 1\d B min: 1\d B", bw)
    delay = ok(results, "delay")
    mean = float(re.search(r"average delay: (-?[\d.]+)", delay).group(1))  # type: ignore[union-attr]
    assert -0.5 < mean < 0.5 and "window: 5" in delay
    assert "waiting for" not in results["hz"].stderr or "publisher" in results["hz"].stderr


def test_services(results: dict[str, subprocess.CompletedProcess[str]]) -> None:
    services = ok(results, "service_list").splitlines()
    assert f"/add_two_ints [{ADD}]" in services
    assert "/servers/get_parameters [rcl_interfaces/srv/GetParameters]" in services
    assert ok(results, "service_type") == f"{ADD}\n"
    assert ok(results, "service_find").split() == ["/add_two_ints"]
    assert ok(results, "call").endswith("response:\nsum: 5\n")


def test_actions(results: dict[str, subprocess.CompletedProcess[str]]) -> None:
    assert ok(results, "action_list") == f"/fibonacci [{FIB}]\n"
    info = ok(results, "action_info")  # the concurrent send_goal may count as a client
    assert re.fullmatch(
        r"Action: /fibonacci\nAction clients: [01]\n(    /_aiorobo_cli_\d+\n)?"
        r"Action servers: 1\n    /servers\n",
        info,
    ), info
    goal = ok(results, "send_goal")
    assert "Goal accepted with ID: " in goal
    assert goal.count("Feedback:") == 4
    assert goal.endswith(
        "Result:\n    sequence:\n    - 0\n    - 1\n    - 1\n    - 2\n    - 3\n    - 5\n"
        "Goal finished with status: SUCCEEDED\n"
    )


def test_parameters_read(results: dict[str, subprocess.CompletedProcess[str]]) -> None:
    assert ok(results, "param_list") == "/servers:\n  gain\n  label\n  use_sim_time\n"
    assert ok(results, "param_get") == "Double value is: 1.5\n"
    describe = ok(results, "param_describe")
    assert describe.startswith("Parameter name: gain\n  Type: double\n  Description: a gain\n")
    dumped = yaml.safe_load(ok(results, "param_dump"))
    assert dumped == {"/servers": {"ros__parameters": {"gain": 1.5, "label": "robot",
                                                        "use_sim_time": False}}}  # fmt: skip


def test_graph_text(results: dict[str, subprocess.CompletedProcess[str]]) -> None:
    dot = ok(results, "graph_dot")
    assert '"n:/talker" -> "t:/chatter";' in dot and '"n:/servers" -> "t:/point";' in dot
    mermaid = ok(results, "graph_mermaid")
    assert mermaid.startswith("flowchart LR") and '(["/talker"])' in mermaid


def test_errors_are_one_line_with_exit_codes(
    results: dict[str, subprocess.CompletedProcess[str]],
) -> None:
    for name, code, text in (
        ("unknown_topic", 2, "error: unknown topic /nope"),
        ("unknown_node", 2, "error: unknown node /nope"),
        ("echo_timeout", 1, "error: timed out after 0.5 s waiting for a publisher on /nothing"),
        ("bad_request", 2, "error: example_interfaces/srv/AddTwoInts_Request: field 'a'"),
    ):
        result = results[name]
        assert result.returncode == code, (name, result.stderr)
        assert text in result.stderr and "Traceback" not in result.stderr
    assert "waiting for a publisher on /nothing..." in results["echo_timeout"].stderr


def test_param_set_and_load(zenoh_graph: ZenohGraph, tmp_path: Path) -> None:
    env = zenoh_graph.env
    result = run_cli(["param", "set", "/servers", "label", "arm"], env)
    assert result.stdout == "Set parameter successful\n", result.stderr
    rejected = run_cli(["param", "set", "/servers", "gain", "50.0"], env)
    assert rejected.returncode == 2 and "Setting parameter failed" in rejected.stderr
    params = tmp_path / "servers.yaml"
    params.write_text("/servers:\n  ros__parameters:\n    label: gripper\n")
    loaded = run_cli(["param", "load", "/servers", str(params)], env)
    assert loaded.stdout == "Set parameter label successful\n", loaded.stderr
    assert run_cli(["param", "get", "/servers", "label"], env).stdout == (
        "String value is: gripper\n"
    )


def test_pub_reaches_echo(zenoh_graph: ZenohGraph) -> None:
    echo = start(["topic", "echo", "/pubtest", "std_msgs/msg/String", "--count", "2"],
                 zenoh_graph.env)  # fmt: skip
    try:
        pub = run_cli(
            ["topic", "pub", "/pubtest", "std_msgs/msg/String", "{data: hi}", "--times", "3",
             "--rate", "20"],
            zenoh_graph.env,
        )  # fmt: skip
        assert pub.returncode == 0, pub.stderr
        assert "publishing #3" in pub.stderr
        out, err = echo.communicate(timeout=20)
    finally:
        stop(echo)
    assert echo.returncode == 0, err
    assert out == "data: hi\n---\ndata: hi\n---\n"


def test_send_goal_full_prints_every_array_in_full(zenoh_graph: ZenohGraph) -> None:
    done = run_cli(
        ["action", "send_goal", "/fibonacci", FIB, "{order: 20}", "--feedback", "--full"],
        zenoh_graph.env,
        timeout=90,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("Feedback:") == 19
    assert "..." not in done.stdout and "<int32" not in done.stdout
    assert done.stdout.count("    - 6765\n") == 2  # the last feedback and the result


def test_pub_onto_a_topic_of_another_type_fails(zenoh_graph: ZenohGraph) -> None:
    done = run_cli(
        ["topic", "pub", "/chatter", "std_msgs/msg/Int32", "{data: 1}", "--once"],
        zenoh_graph.env,
    )
    assert done.returncode == 2, done.stderr
    assert (
        done.stderr.strip()
        .splitlines()[-1]
        .startswith("error: /chatter carries std_msgs/msg/String, not std_msgs/msg/Int32")
    )


def test_pub_fills_auto_header_stamps(zenoh_graph: ZenohGraph) -> None:
    echo = start(
        ["topic", "echo", "/stamped", "geometry_msgs/msg/PoseStamped", "--count", "1", "--json"],
        zenoh_graph.env,
    )
    try:
        pub = run_cli(
            ["topic", "pub", "/stamped", "geometry_msgs/msg/PoseStamped", "{header: auto}",
             "--times", "2", "--rate", "20"],
            zenoh_graph.env,
        )  # fmt: skip
        assert pub.returncode == 0, pub.stderr
        out, err = echo.communicate(timeout=20)
    finally:
        stop(echo)
    assert echo.returncode == 0, err
    stamp = json.loads(out.splitlines()[0])["header"]["stamp"]
    assert abs(stamp["sec"] - time.time()) < 120  # a current stamp, not zero


def test_ctrl_c_cancels_a_goal(zenoh_graph: ZenohGraph) -> None:
    goal = start(["action", "send_goal", "/fibonacci", FIB, "{order: 400}"], zenoh_graph.env)
    deadline = time.monotonic() + 20
    seen = ""
    assert goal.stdout is not None
    while "Goal accepted" not in seen and time.monotonic() < deadline:
        seen += goal.stdout.readline()
    out, err = stop(goal)
    assert goal.returncode == 1, err
    assert "Goal canceled (interrupted)" in seen + out


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz `dot` is not installed")
def test_graph_svg(zenoh_graph: ZenohGraph, tmp_path: Path) -> None:
    target = tmp_path / "graph.svg"
    result = run_cli(["graph", "--format", "svg", "-o", str(target)], zenoh_graph.env)
    assert result.returncode == 0, result.stderr
    svg = target.read_text()
    assert "<svg" in svg and "/talker" in svg and "/chatter" in svg and "/servers" in svg


def test_launch_with_a_process_node(zenoh_graph: ZenohGraph, tmp_path: Path) -> None:
    launch = tmp_path / "two.launch.yaml"
    launch.write_text(
        "nodes:\n"
        f"  - node: {SAMPLES}:talker\n    name: speaker\n    remap: {{chatter: launched}}\n"
        "    parameters: {rate: 50.0}\n"
        f"  - node: {SAMPLES}:listener\n    process: true\n    remap: {{chatter: launched}}\n"
    )
    result = run_cli(["launch", str(launch), "--duration", "6"], zenoh_graph.env)
    assert result.returncode == 0, result.stderr
    assert re.search(r"\[/listener|listener\S*\] /listener heard Hello \d+", result.stdout), (
        result.stdout
    )


def test_unreachable_router_is_one_line() -> None:
    result = run_cli(["--connect", f"tcp/127.0.0.1:{free_port()}", "topic", "list"])
    assert result.returncode == 2
    assert result.stderr.startswith("error: cannot reach a Zenoh router at tcp/127.0.0.1:")
    assert len(result.stderr.strip().splitlines()) == 1
