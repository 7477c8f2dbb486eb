"""Managed nodes against real ROS 2 Jazzy (rclpy, rcl_lifecycle, rmw_cyclonedds_cpp, the
``ros2 lifecycle`` verbs), both ways, on the DDS transport:

- ``ros2 lifecycle nodes / get / list / set`` against an aiorobo LifecycleNode print exactly
  what they print against an rclpy one, and ``aiorobo lifecycle`` prints the same for the same
  verbs against either;
- an rclpy lifecycle node driven by ``aiorobo.lifecycle.manage`` (states, transitions, events)
  and by the LifecycleManager.

Skipped, saying why, where the ROS 2 build (with ros2lifecycle) is absent (see live_ros2.py).
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import pytest

from tests.live.live_ros2 import aiorobo_command, run_isolated

pytestmark = pytest.mark.timeout(900)  # a bound: ros2's CLI takes seconds per verb

HERE = Path(__file__).parent
AIOROBO = HERE / "aiorobo_lifecycle_side.py"
ROS = HERE / "ros_lifecycle_side.py"
#: the verbs, in an order that walks the whole machine and its refusals
VERBS = [
    "nodes",
    "get /camera",
    "list /camera",
    "list /camera -a",
    "set /camera configure",
    "get /camera",
    "list /camera",
    "set /camera activate",
    "get",
    "set /camera configure",  # not valid from active: refused, with the valid ones
    "set /camera deactivate",
    "set /camera cleanup",
    "set /camera bogus",
    "get /nobody",
    "set /camera 1",  # by id
    "get /camera",
]


def _verbs(cli: str, suffix: str = "") -> str:
    """A shell loop running every verb with ``cli`` and printing each one's output and exit
    status."""
    # (the namespace's shell runs with -e: a verb's exit status is caught, not fatal)
    lines = [
        f"echo '== {verb}'; s=0; {cli} {verb}{suffix} 2>&1 || s=$?; echo rc=$s" for verb in VERBS
    ]
    return "; ".join(lines)


def _aiorobo(*args: str) -> str:
    words = ["env", "-u", "LD_LIBRARY_PATH", "-u", "PYTHONPATH", "AIOROBO_TRANSPORT=dds",
             sys.executable, "-m", "aiorobo.cli", *args]  # fmt: skip
    return " ".join(shlex.quote(w) for w in words)


def _with_camera(camera: str, then: str, log: str = "/tmp/camera.log") -> str:
    """Start ``camera`` (it prints READY once it serves), wait for it, run ``then``, stop the
    camera; then print a bare ``==`` and the camera's output."""
    wait = f"for _ in $(seq 300); do grep -q READY {log} && break; sleep 0.2; done"
    return (
        f"{camera} > {log} 2>&1 & camera=$!; {wait}; {then}; kill $camera; wait $camera || true; "
        f"echo '=='; cat {log}"
    )


RCLPY_CAMERA = f"python3 {ROS} 150"
AIOROBO_CAMERA = aiorobo_command(AIOROBO, "camera")


def _sections(out: str) -> list[tuple[str, str]]:
    """Each verb with its output and exit status, in order (the camera's log, after a bare
    ``==``, left out)."""
    transcript = out.split("\n==\n")[0]
    blocks = [block.partition("\n") for block in transcript.split("== ")[1:]]
    return [(verb, body.rstrip("\n")) for verb, _, body in blocks]


@pytest.fixture(scope="module")
def transcripts() -> dict[str, list[tuple[str, str]]]:
    """Every verb's output: ros2 and aiorobo CLIs, against an rclpy and an aiorobo camera."""
    probe = run_isolated("ros2 lifecycle -h > /dev/null && echo HAVE", timeout=60)
    if "HAVE" not in probe.stdout:
        pytest.skip("the ROS 2 build has no ros2lifecycle (ros2cli's lifecycle verbs)")
    clis = {
        "ros2": _verbs("ros2 lifecycle", " --no-daemon"),
        "aiorobo": _verbs(_aiorobo("lifecycle")),
    }
    out = {}
    for camera_name, camera in (("rclpy", RCLPY_CAMERA), ("aiorobo", AIOROBO_CAMERA)):
        # one namespace per camera, a fresh camera for each CLI
        runs = [_with_camera(camera, verbs, f"/tmp/{cli}.log") for cli, verbs in clis.items()]
        result = run_isolated("; echo '##'; ".join(runs), timeout=540)
        for cli_name, transcript in zip(clis, result.stdout.split("\n##\n"), strict=False):
            sections = out[f"{cli_name} -> {camera_name}"] = _sections(transcript)
            assert [verb for verb, _ in sections] == VERBS, result.stdout + result.stderr
    return out


def test_ros2_lifecycle_sees_an_aiorobo_node_as_an_rclpy_one(
    transcripts: dict[str, list[tuple[str, str]]],
) -> None:
    ours, theirs = transcripts["ros2 -> aiorobo"], transcripts["ros2 -> rclpy"]
    assert ours == theirs
    said = dict(ours[:5])  # the first five verbs differ from each other
    assert said["nodes"] == "/camera\nrc=0"
    assert said["get /camera"] == "unconfigured [1]\nrc=0"
    assert said["list /camera -a"].count("\n- ") == 24  # the 25 edges of the graph
    assert said["set /camera configure"] == "Transitioning successful\nrc=0"
    assert ours[8] == ("get", "/camera: active [3]\nrc=0")
    assert ours[12] == (
        "set /camera bogus",
        "Unknown transition requested, available ones are:\n- configure [1]\n- shutdown [5]\nrc=1",
    )
    assert ours[-1] == ("get /camera", "inactive [2]\nrc=0")


@pytest.mark.parametrize("camera", ["aiorobo", "rclpy"])
def test_aiorobo_lifecycle_prints_what_ros2_lifecycle_prints(
    transcripts: dict[str, list[tuple[str, str]]], camera: str
) -> None:
    assert transcripts[f"aiorobo -> {camera}"] == transcripts[f"ros2 -> {camera}"]


def _lines(out: str, prefix: str) -> list[str]:
    return [line for line in out.splitlines() if line.startswith(prefix)]


def test_aiorobo_client_and_manager_drive_an_rclpy_lifecycle_node() -> None:
    side = aiorobo_command(AIOROBO, "refused") + "; " + aiorobo_command(AIOROBO, "manager")
    side += "; " + aiorobo_command(AIOROBO, "client")
    result = run_isolated(_with_camera(RCLPY_CAMERA, side), timeout=300)
    out = result.stdout
    assert _lines(out, "REFUSED") == [
        "REFUSED InvalidLifecycleTransition node /camera in state unconfigured cannot take "
        "transition 'activate' (valid now: configure, shutdown)"
    ], out + result.stderr
    assert _lines(out, "UP") == ["UP active"], out + result.stderr
    assert _lines(out, "RESET") == ["RESET unconfigured"]
    assert _lines(out, "STATES") == [
        "STATES ['unknown', 'unconfigured', 'inactive', 'active', 'finalized', 'configuring', "
        "'cleaningup', 'shuttingdown', 'activating', 'deactivating', 'errorprocessing']"
    ]
    assert _lines(out, "GRAPH") == ["GRAPH 25"]
    assert _lines(out, "NOW") == [
        "NOW inactive", "NOW active", "NOW inactive", "NOW unconfigured", "NOW finalized"
    ]  # fmt: skip
    assert _lines(out, "AVAILABLE") == [
        "AVAILABLE ['cleanup', 'activate', 'shutdown']",
        "AVAILABLE ['deactivate', 'shutdown']",
        "AVAILABLE ['cleanup', 'activate', 'shutdown']",
        "AVAILABLE ['configure', 'shutdown']",
    ]
    # the hooks ran in rclpy, in that order (manager: configure, activate, deactivate, cleanup)
    bring_up_and_reset = ["configure", "activate", "deactivate", "cleanup"]
    assert _lines(out, "HOOK") == [
        f"HOOK {hook}" for hook in [*bring_up_and_reset, *bring_up_and_reset, "shutdown"]
    ]
    # rcl_lifecycle's events carry only their states: read as the edges between them
    assert _lines(out, "EVENT") == [
        "EVENT configure unconfigured configuring",
        "EVENT transition_success configuring inactive",
        "EVENT activate inactive activating",
        "EVENT transition_success activating active",
        "EVENT deactivate active deactivating",
        "EVENT transition_success deactivating inactive",
        "EVENT cleanup inactive cleaningup",
        "EVENT transition_success cleaningup unconfigured",
        "EVENT shutdown unconfigured shuttingdown",
        "EVENT transition_success shuttingdown finalized",
    ]
