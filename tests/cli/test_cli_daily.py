"""The command line's small daily habits: --version, bare flags in help, --transport after
the subcommand, and a one-line hint for a module that calls aiorobo.run() when imported."""

from __future__ import annotations

import os
from pathlib import Path

from tests.cli.cli_helpers import run_cli

MEMORY = dict(os.environ, AIOROBO_TRANSPORT="memory")

TOUR = """
import aiorobo
from aiorobo import Node

node = Node("tour")
aiorobo.run(node)
"""

LAUNCH = """
nodes:
  - node: guarded.py:node
"""

GUARDED = """
import aiorobo
from aiorobo import Node

node = Node("guarded")

if __name__ == "__main__":
    aiorobo.run(node)
"""


def test_version() -> None:
    done = run_cli(["--version"])
    assert done.returncode == 0
    assert done.stdout.startswith("aiorobo ")


def test_flags_are_shown_without_a_type() -> None:
    done = run_cli(["topic", "echo", "--help"], env=dict(os.environ, COLUMNS="120"))
    once = next(line for line in done.stdout.splitlines() if "--once" in line)
    assert "<bool>" not in once
    count = next(line for line in done.stdout.splitlines() if "--count" in line)
    assert "<int>" in count


def test_run_explains_the_main_guard(tmp_path: Path) -> None:
    (tmp_path / "tour.py").write_text(TOUR)
    done = run_cli(["run", str(tmp_path / "tour.py") + ":node", "--duration", "1"], env=MEMORY)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert 'if __name__ == "__main__":' in lines[0] and "aiorobo.run()" in lines[0]


def test_launch_accepts_transport_after_the_subcommand(tmp_path: Path) -> None:
    (tmp_path / "guarded.py").write_text(GUARDED)
    (tmp_path / "nodes.launch.yaml").write_text(LAUNCH)
    env = dict(os.environ)
    env.pop("AIOROBO_TRANSPORT", None)
    done = run_cli(
        ["launch", str(tmp_path / "nodes.launch.yaml"), "--transport", "memory", "--duration", "1"],
        env=env,
    )
    assert done.returncode == 0, done.stderr
    unknown = run_cli(["launch", str(tmp_path / "nodes.launch.yaml"), "--transport", "carrier"])
    assert unknown.returncode == 2 and "unknown transport 'carrier'" in unknown.stderr
