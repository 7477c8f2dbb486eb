"""`aiorobo bag info | reindex | play | record` through the command line."""

from __future__ import annotations

from pathlib import Path

import anyio
from typer.testing import CliRunner

from aiorobo.cli import app
from tests.bag.bag_helpers import record_traffic

runner = CliRunner()


def test_info_prints_like_ros2_bag_info(tmp_path: Path) -> None:
    summary, _ = anyio.run(record_traffic, tmp_path / "bag")
    result = runner.invoke(app, ["bag", "info", str(tmp_path / "bag")])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0] == "Files:             bag_0.mcap"
    assert "Storage id:        mcap" in lines
    assert f"Messages:          {summary.metadata.message_count}" in lines
    assert (
        "Topic: /chatter | Type: std_msgs/msg/String | Count: 12 | Serialization Format: cdr"
        in result.output
    )
    duration = summary.metadata.duration
    assert f"Duration:          {duration // 10**9}.{duration % 10**9:09d}s" in lines


def test_reindex_and_play_on_the_memory_transport(tmp_path: Path) -> None:
    anyio.run(record_traffic, tmp_path / "bag")
    (tmp_path / "bag" / "metadata.yaml").unlink()
    result = runner.invoke(app, ["bag", "reindex", str(tmp_path / "bag")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "bag" / "metadata.yaml").exists()
    played = runner.invoke(
        app,
        [
            "--transport",
            "memory",
            "bag",
            "play",
            str(tmp_path / "bag"),
            "-r",
            "4",
            "--topics",
            "/chatter,/robot/point",
            "--remap",
            "/chatter:=/talk",
        ],
    )
    assert played.exit_code == 0, played.output
    assert "Published 24 messages (/robot/point: 12, /talk: 12)" in played.output
    assert "[RUNNING]  Bag Time" in played.output


def test_clear_errors_exit_2(tmp_path: Path) -> None:
    for args, text in [
        (["bag", "info", str(tmp_path / "none")], "no bag at"),
        (["bag", "record"], "give topics to record, or -a"),
        (["bag", "play", str(tmp_path), "--remap", "oops"], "invalid --remap"),
    ]:
        result = runner.invoke(app, args)
        assert result.exit_code == 2, (args, result.output)
        assert text in result.output
        assert "Traceback" not in result.output
