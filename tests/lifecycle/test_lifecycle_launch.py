"""The ``lifecycle:`` section of launch files: parsed with clear errors, and run in process."""

from __future__ import annotations

from pathlib import Path

import anyio
import pytest

from aiorobo import Context
from aiorobo.tools.launch import LaunchError, LifecycleSection, parse_launch, run_launch

HERE = Path(__file__).resolve().parent

LAUNCH = """
nodes:
  - node: lifecycle_nodes.py:chain
    parameters: {fail: %s}
lifecycle:
  nodes: [map, /planner, /controller]
  timeout: 20
"""


def test_the_section_is_parsed() -> None:
    launch = parse_launch(LAUNCH % "nobody", base=HERE)
    assert launch.lifecycle == LifecycleSection(("/map", "/planner", "/controller"), True, 20.0)
    assert parse_launch("nodes:\n  - node: a.py:n\n", base=HERE).lifecycle is None


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ("lifecycle: [a]", "must be a mapping"),
        ("lifecycle: {nodes: []}", "'nodes' must be a list"),
        ("lifecycle: {nodes: [/a], timeout: -1}", "'timeout' must be positive"),
        ("lifecycle: {nodes: [/a], timeout: soon}", "'timeout' must be a number"),
        ("lifecycle: {nodes: [/a], autostart: maybe}", "'autostart' must be true or false"),
        ("lifecycle: {nodes: [/a], order: 1}", "unknown key"),
    ],
)
def test_a_bad_section_is_a_clear_error(section: str, message: str) -> None:
    with pytest.raises(LaunchError, match=message):
        parse_launch(f"nodes:\n  - node: a.py:n\n{section}\n", base=HERE)


async def _launch(failing: str) -> tuple[list[str], list[tuple[str, str]]]:
    lines: list[str] = []
    stop = anyio.Event()

    def echo(line: str) -> None:
        lines.append(line)
        if line.startswith("[launch] lifecycle"):
            stop.set()

    launch = parse_launch(LAUNCH % (failing or "nobody"), base=HERE)
    with anyio.fail_after(60):
        report = await run_launch(
            launch,
            context=Context(transport="memory"),
            echo=echo,
            handle_signals=False,
            stop=stop,
        )
    return lines, report.crashes


@pytest.mark.anyio
async def test_the_manager_brings_the_nodes_up_and_down_in_order(
    capsys: pytest.CaptureFixture[str],
) -> None:
    lines, crashes = await _launch("")
    assert crashes == []
    assert "[launch] lifecycle: /map, /planner, /controller active" in lines
    assert capsys.readouterr().out.splitlines() == [
        "configure map",
        "configure planner",
        "configure controller",
        "activate map",
        "activate planner",
        "activate controller",
        "deactivate controller",
        "deactivate planner",
        "deactivate map",
    ]


@pytest.mark.anyio
async def test_a_failed_bring_up_is_reported_with_the_reason(
    capsys: pytest.CaptureFixture[str],
) -> None:
    lines, crashes = await _launch("planner")
    assert [who for who, _ in crashes] == ["lifecycle_manager"]
    assert "planner has no map file" in crashes[0][1] and "/planner" in crashes[0][1]
    assert any(line.startswith("[launch] lifecycle bring-up failed: ") for line in lines)
    assert capsys.readouterr().out.splitlines() == ["configure map"]
