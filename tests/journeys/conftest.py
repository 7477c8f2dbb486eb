"""Fixtures of the journeys: a Jupyter kernelspec for this interpreter, and a clean child
environment for subprocesses that play the user's own scripts and suites."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

KERNEL = "aiorobo-journey"
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def kernel_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A kernelspec that runs this interpreter, as a user's notebook server would."""
    pytest.importorskip("ipykernel")
    pytest.importorskip("nbclient")
    spec = tmp_path / "kernels" / KERNEL
    spec.mkdir(parents=True)
    argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    (spec / "kernel.json").write_text(
        json.dumps({"argv": argv, "display_name": "aiorobo journey", "language": "python"})
    )
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path))
    return KERNEL


@pytest.fixture
def user_env() -> dict[str, str]:
    """The environment of a user's shell: this interpreter's packages, the memory transport,
    and no Zenoh configuration inherited from the test run."""
    env = dict(os.environ, PYTHONUNBUFFERED="1", PYTHONPATH=str(REPO))
    for key in ("AIOROBO_TRANSPORT", "ZENOH_CONFIG_OVERRIDE", "ZENOH_SESSION_CONFIG_URI"):
        env.pop(key, None)
    return env
