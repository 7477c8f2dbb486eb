"""Launch files and node targets: parsing errors, two nodes talking in one process, crash
reports with the node's name and respawn, on the memory transport."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from aiorobo import Context
from aiorobo.tools.launch import LaunchError, parse_launch, run_launch
from aiorobo.tools.node_loader import TargetError, load_nodes, ros_argv

SAMPLES = Path(__file__).resolve().parents[1] / "cli" / "sample_nodes.py"


def test_ros_argv_orders_files_before_single_parameters() -> None:
    argv = ros_argv(
        name="t",
        namespace="robot1",
        remaps={"chatter": "talk"},
        parameters={"rate": 2.0, "names": ["a", "b"], "on": True},
        params_files=["p.yaml"],
    )
    assert argv == [
        "--ros-args",
        "-r", "chatter:=talk",
        "--params-file", "p.yaml",
        "-p", "rate:=2.0",
        "-p", "names:=[a, b]",
        "-p", "on:=true",
        "-r", "__node:=t",
        "-r", "__ns:=/robot1",
    ]  # fmt: skip


def test_load_nodes_applies_names_remaps_and_parameters() -> None:
    argv = ros_argv(name="speaker", namespace="/r1", remaps=["chatter:=talk"],
                    parameters={"rate": 5.0})  # fmt: skip
    (node,) = load_nodes(f"{SAMPLES}:talker", argv)
    assert node.fqn == "/r1/speaker"
    assert node.get_parameter("rate") == 5.0
    assert node.resolve_topic_name("chatter") == "/r1/talk"


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("no_colon", "write module:attribute"),
        ("no_such_module_xyz:node", "cannot import module 'no_such_module_xyz'"),
        (f"{SAMPLES}:missing", "has no attribute 'missing'"),
        (f"{SAMPLES}:annotations", "not a Node"),
        ("/nonexistent/file.py:node", "no such file"),
    ],
)
def test_bad_targets_say_why(target: str, message: str) -> None:
    with pytest.raises(TargetError, match=message):
        load_nodes(target)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("nodes: []\n", "'nodes:' list"),
        ("nodes:\n  - name: x\n", "entry 1: 'node' must be module:attribute"),
        ("nodes:\n  - node: a:b\n    colour: red\n", "unknown key\\(s\\) colour"),
        ("nodes:\n  - node: a:b\n    remap: 3\n", "'remap' must be"),
        ("nodes:\n  - node: a:b\n    parameters: [1]\n", "'parameters' must be a mapping"),
        ("nodes: [\n", "not valid YAML"),
    ],
)
def test_launch_file_errors_name_the_entry(text: str, message: str) -> None:
    with pytest.raises(LaunchError, match=message):
        parse_launch(text)


def _launch_text(*entries: str) -> str:
    return "nodes:\n" + "".join(entries)


@pytest.mark.anyio
async def test_two_nodes_talk_in_one_process(capsys: pytest.CaptureFixture[str]) -> None:
    launch = parse_launch(
        _launch_text(
            f"  - node: {SAMPLES}:talker\n    namespace: /robot1\n    remap: {{chatter: talk}}\n"
            "    parameters: {rate: 100.0, prefix: Hi}\n",
            f"  - node: {SAMPLES}:listener\n    namespace: /robot1\n    remap: [chatter:=talk]\n",
        )
    )
    lines: list[str] = []
    report = await run_launch(
        launch, context=Context(transport="memory"), duration=0.5, echo=lines.append,
        handle_signals=False,
    )  # fmt: skip
    heard = [line for line in capsys.readouterr().out.splitlines() if "heard" in line]
    assert re.fullmatch(r"/robot1/listener heard Hi \d+", heard[0])  # remapped, renamed
    assert len(heard) >= 5
    assert report.crashes == [] and lines == []


@pytest.mark.anyio
async def test_crash_is_reported_with_the_node_name_and_respawned() -> None:
    launch = parse_launch(
        _launch_text(
            f"  - node: {SAMPLES}:crasher\n    name: fragile\n    respawn: true\n"
            "    respawn_delay: 0.05\n",
            f"  - node: {SAMPLES}:crasher\n",
        )
    )
    lines: list[str] = []
    report = await run_launch(
        launch, context=Context(transport="memory"), duration=0.6, echo=lines.append,
        handle_signals=False,
    )  # fmt: skip
    fragile = [line for line in lines if "/fragile crashed: RuntimeError: boom" in line]
    assert len(fragile) >= 2 and "restarting in 0.05 s" in fragile[0]
    once = [line for line in lines if "node /crasher crashed" in line]
    assert once == ["[launch] node /crasher crashed: RuntimeError: boom"]
    assert report.restarts == len(fragile)


@pytest.mark.anyio
async def test_launch_ends_when_every_node_has_ended() -> None:
    launch = parse_launch(_launch_text(f"  - node: {SAMPLES}:crasher\n"))
    report = await run_launch(
        launch, context=Context(transport="memory"), echo=lambda _: None, handle_signals=False
    )
    assert report.crashes == [("/crasher", "RuntimeError: boom")]
