"""The frames picture (view_frames) as DOT, Mermaid and SVG, from a Buffer's frames table."""

from __future__ import annotations

import shutil

import pytest

from aiorobo.tf import Buffer
from aiorobo.tools.tf_frames import frames_picture, render, to_dot, to_mermaid

NS = 1_000_000_000
UNIT = (0.0, 0.0, 0.0, 1.0)


def buffer() -> Buffer:
    b = Buffer()
    b.set_pose("base", "odom", 1 * NS, (1.0, 0, 0, *UNIT), "/robot")
    b.set_pose("base", "odom", 3 * NS, (1.0, 0, 0, *UNIT), "/robot")
    b.set_pose("laser", "base", 0, (0.1, 0, 0, *UNIT), '/st"atic', is_static=True)
    return b


def test_dot_has_one_edge_per_child_with_its_facts() -> None:
    dot = to_dot(frames_picture(buffer(), recorded_at=4 * NS))
    assert dot.startswith("digraph frames {") and dot.endswith("}\n")
    assert '"odom" -> "base" [label="Broadcaster: /robot\\nAverage rate: 1.000 Hz\\n' in dot
    assert "Most recent transform: 3.000000\\nBuffer length: 2.000 s" in dot
    assert '"base" -> "laser" [label="Broadcaster: /st\\"atic\\nStatic' in dot  # quoted
    assert 'label="Recorded at time: 4.000000"' in dot
    assert '"no tf data received"' in to_dot(frames_picture(Buffer()))


def test_mermaid_is_top_down_with_labelled_edges() -> None:
    text = to_mermaid(frames_picture(buffer()))
    lines = text.splitlines()
    assert lines[0] == "flowchart TD"
    assert '  f2(["odom"])' in lines
    assert any(line.startswith('  f2 -->|"Broadcaster: /robot<br/>') for line in lines)
    assert "#quot;" in text  # a quote in a label is escaped


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed")
def test_svg_through_graphviz() -> None:
    assert b"<svg" in render(frames_picture(buffer()), "svg")


def test_unknown_format() -> None:
    with pytest.raises(ValueError, match="unknown frames format 'pdf'"):
        render(frames_picture(buffer()), "pdf")
