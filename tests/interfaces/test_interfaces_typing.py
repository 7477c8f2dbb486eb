"""mypy accepts list input for array fields and rejects unknown field names."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

GOOD = """
import numpy as np
from interfaces.sensor_msgs.msg import PointCloud2
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.builtin_interfaces.msg import Duration, Time

cloud = PointCloud2(data=[1, 2, 3], height=1)
cloud2 = PointCloud2(data=np.zeros(3, np.uint8))
request = AddTwoInts.Request(a=1, b=2)
total: int = request.a + request.b
feedback = Fibonacci.Feedback(partial_sequence=[0, 1, 1])
seconds: float = Time.from_seconds(1.5).to_seconds()
later: Time = Time(sec=1) + Duration(sec=2)
"""

BAD = """
from interfaces.sensor_msgs.msg import PointCloud2
from interfaces.example_interfaces.srv import AddTwoInts

cloud = PointCloud2(dataa=[1, 2, 3])
request = AddTwoInts.Request(a="one")
"""


def _mypy(tmp_path: Path, source: str) -> subprocess.CompletedProcess[str]:
    snippet = tmp_path / "snippet.py"
    snippet.write_text(source)
    command = [
        sys.executable,
        "-m",
        "mypy",
        "--strict",
        "--no-error-summary",
        "--cache-dir",
        str(Path("/tmp") / "aiorobo-mypy-cache"),
        "--config-file",
        str(ROOT / "pyproject.toml"),
        str(snippet),
    ]
    return subprocess.run(command, cwd=ROOT, capture_output=True, text=True, check=False)


@pytest.mark.slow
def test_list_input_type_checks_and_wrong_names_do_not(tmp_path: Path) -> None:
    good = _mypy(tmp_path, GOOD)
    assert good.returncode == 0, good.stdout + good.stderr
    bad = _mypy(tmp_path, BAD)
    assert bad.returncode == 1
    assert 'Unexpected keyword argument "dataa"' in bad.stdout
    assert 'Argument "a"' in bad.stdout and '"str"' in bad.stdout
