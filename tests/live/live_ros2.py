"""Running real ROS 2 (Jazzy, rclpy on rmw_cyclonedds_cpp) next to aiorobo, for tests/live.

The ROS 2 build is not part of the project: point ``AIOROBO_LIVE_ROS2`` at the folder that holds
its ``run_isolated.sh`` (``../shared/live-ros2`` next to the repository is looked at too) and
``LIVEROS_HOME`` at the build. ``run_isolated.sh CMD`` runs CMD in a private network and PID
namespace holding only ``lo``, with a loopback-only Cyclone configuration and domain 42; the
aiorobo side runs there as well, with this interpreter, on the same configuration.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def live_dir() -> Path:
    """The folder with ``run_isolated.sh``, or skip the test saying why."""
    candidates = [os.environ.get("AIOROBO_LIVE_ROS2", "")]
    candidates += [
        str(ROOT.parent / "shared" / "live-ros2"),
        str(ROOT.parents[1] / "shared" / "live-ros2"),
    ]
    for candidate in candidates:
        if candidate and (Path(candidate) / "run_isolated.sh").exists():
            home = Path(os.environ.get("LIVEROS_HOME", Path(tempfile.gettempdir()) / "liveros"))
            if not (home / "install" / "setup.bash").exists():
                pytest.skip(f"the ROS 2 build is absent (no install/setup.bash under {home})")
            if subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode != 0:
                pytest.skip("no private network namespace on this machine (unshare -n)")
            return Path(candidate)
    pytest.skip("no live ROS 2 here (set AIOROBO_LIVE_ROS2 to the folder of run_isolated.sh)")


def aiorobo_command(script: Path, *args: str) -> str:
    """The shell words that run an aiorobo script inside the namespace (ROS's own
    LD_LIBRARY_PATH and PYTHONPATH removed, so the binding loads its own library)."""
    words = ["env", "-u", "LD_LIBRARY_PATH", "-u", "PYTHONPATH", "AIOROBO_TRANSPORT=dds",
             sys.executable, str(script), *args]  # fmt: skip
    return " ".join(shlex.quote(w) for w in words)


def run_isolated(command: str, timeout: float = 90) -> subprocess.CompletedProcess[str]:
    """Run ``command`` (shell) in the isolated ROS 2 namespace; output captured."""
    env = dict(os.environ)
    env.setdefault("LIVEROS_HOME", str(Path(tempfile.gettempdir()) / "liveros"))
    return subprocess.run(
        [str(live_dir() / "run_isolated.sh"), command],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )
