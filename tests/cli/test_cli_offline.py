"""The CLI without any other process: help with an example on every command, the interface
commands, input errors (exit code 2, one line), and run/launch/demo on the memory transport."""

from __future__ import annotations

import os
import re
import signal
import time
from typing import Any

import pytest
import typer.main
from typer.testing import CliRunner

from aiorobo.cli import app
from tests.cli.cli_helpers import SAMPLES, run_cli, start, stop

MEMORY = dict(os.environ, AIOROBO_TRANSPORT="memory")
runner = CliRunner()


def _commands(group: Any, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    found: list[tuple[str, ...]] = []
    for name, command in group.commands.items():
        path = (*prefix, name)
        if hasattr(command, "commands"):
            found += _commands(command, path)
        else:
            found.append(path)
    return found


ALL_COMMANDS = _commands(typer.main.get_command(app))


def test_the_issue_commands_exist() -> None:
    wanted = {
        ("run",), ("launch",), ("demo",), ("graph",),
        *(("topic", c) for c in ("list", "info", "type", "echo", "hz", "bw", "delay", "pub",
                                 "find")),
        *(("service", c) for c in ("list", "type", "call", "find")),
        *(("action", c) for c in ("list", "info", "send_goal")),
        ("node", "list"), ("node", "info"),
        *(("param", c) for c in ("list", "get", "set", "dump", "load", "describe")),
        *(("interface", c) for c in ("list", "show", "package", "generate")),
    }  # fmt: skip
    assert wanted <= set(ALL_COMMANDS)


@pytest.mark.parametrize("path", ALL_COMMANDS, ids=" ".join)
def test_every_command_has_help_with_an_example(path: tuple[str, ...]) -> None:
    result = runner.invoke(app, [*path, "--help"])
    assert result.exit_code == 0, result.output
    assert "Example: aiorobo " in result.output or path[0] in ("router", "bag", "foxglove")


def test_interface_list_package_show() -> None:
    listing = runner.invoke(app, ["interface", "list"]).output
    assert listing.startswith("Messages:\n    action_msgs/msg/GoalInfo\n")
    assert "Services:\n" in listing and "    std_srvs/srv/Trigger\n" in listing
    assert f"Actions:\n    {'action_tutorials_interfaces/action/Fibonacci'}" in listing
    only = runner.invoke(app, ["interface", "list", "-s"]).output
    assert "std_msgs/msg/String" not in only and "std_srvs/srv/SetBool" in only
    assert runner.invoke(app, ["interface", "package", "std_srvs"]).output == (
        "std_srvs/srv/Empty\nstd_srvs/srv/SetBool\nstd_srvs/srv/Trigger\n"
    )
    shown = runner.invoke(app, ["interface", "show", "geometry_msgs/msg/PoseStamped"]).output
    assert "std_msgs/Header header\n\tbuiltin_interfaces/Time stamp\n\t\tint32 sec\n" in shown
    assert runner.invoke(
        app, ["interface", "show", "example_interfaces/srv/AddTwoInts"]
    ).output == ("int64 a\nint64 b\n---\nint64 sum\n")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["interface", "show", "std_msgs/msg/Nope"], "unknown interface type 'std_msgs/msg/Nope'"),
        (["interface", "package", "nope_msgs"], "unknown interface package 'nope_msgs'"),
        (["topic", "pub", "/x", "std_msgs/msg/String", "{data: [1}"], "invalid YAML"),
        (["topic", "pub", "/x", "std_msgs/msg/String", "{dta: hi}"], "field 'dta': no such field"),
        (["topic", "pub", "/x", "std_msgs/msg/Nope", "{}"], "unknown interface type"),
        (
            ["--transport", "memory", "service", "call", "/s", "std_msgs/msg/String"],
            "is not a service type",
        ),
        (["--transport", "bogus", "topic", "list"], "unknown transport 'bogus'"),
        (["--transport", "memory", "graph", "--format", "gif"], "unknown format 'gif'"),
        (["--transport", "memory", "topic", "find", "nope/Nope"], "unknown interface type"),
        (["--transport", "memory", "run", "no_such_module_q:node"], "cannot import module"),
        (["launch", "/nonexistent/launch.yaml"], "cannot read launch file"),
    ],
)
def test_input_errors_are_one_line_with_exit_code_2(args: list[str], message: str) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]


def test_echo_timeout_on_memory_exits_1() -> None:
    args = ["--transport", "memory", "topic", "echo", "/none", "std_msgs/msg/String"]
    result = runner.invoke(app, [*args, "--timeout", "0.2"])
    assert result.exit_code == 1
    assert "waiting for a publisher on /none..." in result.output
    assert "error: timed out after 0.2 s waiting for a publisher on /none" in result.output


def test_run_two_nodes_of_one_target_on_memory() -> None:
    result = run_cli(["run", f"{SAMPLES}:pair", "-p", "rate:=50.0", "-p", "prefix:=Yo",
                      "--duration", "0.5"], MEMORY)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert re.search(r"^/listener heard Yo \d+$", result.stdout, re.MULTILINE)


def test_run_renames_and_remaps_with_ros_args() -> None:
    result = run_cli(
        ["run", f"{SAMPLES}:listener", "--duration", "0.3", "--ros-args", "-r",
         "__node:=ear", "-r", "__ns:=/robot2"],
        MEMORY,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    bad = run_cli(["run", f"{SAMPLES}:talker", "--ros-args", "--bogus"], MEMORY)
    assert bad.returncode == 2 and "unknown ROS arguments: --bogus" in bad.stderr


def test_launch_on_memory_stops_on_sigint(tmp_path: os.PathLike[str]) -> None:
    launch = os.path.join(tmp_path, "pair.launch.yaml")
    with open(launch, "w") as file:
        file.write(
            "nodes:\n"
            f"  - node: {SAMPLES}:talker\n    namespace: /r\n    parameters: {{rate: 50.0}}\n"
            f"  - node: {SAMPLES}:listener\n    namespace: /r\n"
        )
    process = start(["launch", launch], MEMORY)
    assert process.stdout is not None
    deadline = time.monotonic() + 20
    first = ""
    while "heard" not in first and time.monotonic() < deadline:
        first = process.stdout.readline()
    process.send_signal(signal.SIGINT)
    try:  # one SIGINT only: stop() would send a second one if shutdown took a moment
        out, err = process.communicate(timeout=20)
    finally:
        stop(process)
    assert re.fullmatch(r"/r/listener heard Hello \d+\n", first)
    assert "[launch] SIGINT: stopping every node" in out
    assert process.returncode == 0, err


def test_process_nodes_need_a_network_transport(tmp_path: os.PathLike[str]) -> None:
    launch = os.path.join(tmp_path, "p.launch.yaml")
    with open(launch, "w") as file:
        file.write(f"nodes:\n  - node: {SAMPLES}:talker\n    process: true\n")
    result = run_cli(["launch", launch], MEMORY)
    assert result.returncode == 2 and "--transport zenoh" in result.stderr


def test_demo_still_works() -> None:
    result = run_cli(["demo", "--count", "2", "--rate", "50"], MEMORY)
    assert result.returncode == 0, result.stderr
    assert "result:   [0, 1, 1, 2, 3, 5]" in result.stdout
