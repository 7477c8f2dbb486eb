"""A command whose optional dependency is not installed says which extra to install."""

from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import sys
sys.modules["mcap"] = None  # as if the 'bag' extra were not installed
sys.argv = ["aiorobo", "bag", "info", "/nonexistent"]
from aiorobo.cli import main
main()
"""


def test_bag_command_without_the_bag_extra() -> None:
    result = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2, result.stderr
    assert "pip install 'aiorobo[bag]'" in result.stderr
    assert "Traceback" not in result.stderr
