"""Every example script runs to its end and prints what it should.

The scripts start all at once (one subprocess each) so that the whole set takes about as long
as the slowest one; each test then checks one script's output. With the Zenoh transport
available, the same scripts run again with ``--zenoh`` against a loopback router.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from aiorobo.pytest_plugin import zenoh_available

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TIMEOUT = 60.0

#: script -> (arguments for a fast run, regular expressions its output must contain, in order)
CASES: dict[str, tuple[list[str], list[str]]] = {
    "string_pubsub.py": (
        ["--count", "3", "--rate", "50"],
        [
            r'\[string_publisher\] Published: "Hello ROS 2! Count: 0"',
            r'\[string_subscriber\] Received: "Hello ROS 2! Count: 0"',
            r'\[string_subscriber\] Received: "Hello ROS 2! Count: 2"',
        ],
    ),
    "sensor_publisher_qos.py": (
        ["--count", "3", "--rate", "50"],
        [
            r"publishing on /scan with .*BEST_EFFORT.*",
            r"scan 0: min range 2.00 m",
            r"scan 2: min range 2.20 m",
            r"received 3, dropped 0",
        ],
    ),
    "multi_subscriber.py": (
        ["--count", "3", "--rate", "50"],
        [r"Processing fused sensor data \(1\)", r"Processing fused sensor data \(3\)"],
    ),
    "synchronized_subscriber.py": (
        ["--count", "3", "--rate", "50"],
        [r"Received synchronized messages \(skew 0 ns\)"] * 3,
    ),
    "add_two_ints.py": (
        ["--requests", "3"],
        [r"Request: 2 \+ 20 = 22", r"Got result: 0", r"Got result: 11", r"Got result: 22"],
    ),
    "add_two_ints_sync_client.py": (["5", "7"], [r"^Result: 12$"]),
    "motor_control_server.py": (
        [],
        [
            r"enable=True -> True: Motors enabled successfully",
            r"enable=True -> True: Motors already enabled",
            r"enable=False -> True: Motors disabled successfully",
        ],
    ),
    "fibonacci_action.py": (
        ["--order", "5", "--period", "0.01"],
        [
            r"\[fibonacci_client\] Goal accepted",
            r"\[fibonacci_client\] Feedback: \[0, 1, 1\]",
            r"\[fibonacci_client\] Result: \[0, 1, 1, 2, 3, 5\]",
        ],
    ),
    "fibonacci_cancel.py": (
        ["--cancel-after", "0.2", "--period", "0.05"],
        [
            r"Canceling goal",
            r"Goal successfully canceled",
            r"final status: CANCELED",
            r"\[cancellable_client\] Feedback: 3 numbers",
            r"second goal: CANCELED",
        ],
    ),
    "navigation_server.py": (
        ["--step", "0.01", "--steps", "4"],
        [
            r"goal \(3, 4\) accepted",
            r"goal \(1, 1\) while busy: rejected",
            r"distance remaining 3.75 m",
            r"distance remaining 0.00 m",
            r"arrived: success=True, total distance 5.0 m",
            r"Invalid goal position \(50.0, 0.0\)",
            r"goal \(50, 0\): rejected",
        ],
    ),
    "robot_status_publisher.py": (
        ["--count", "2", "--rate", "50"],
        [
            r"set_mode\(autonomous\): mode is autonomous",
            r"set_mode\(flying\): unknown mode 'flying'",
            r"^RobotStatus\(robot_name='Robot_01', battery_level=8\d.5, temperature=45.2\d*, "
            r"motors_enabled=True, current_pose=Pose\(",
        ],
    ),
    "pipeline.py": (
        ["--count", "4", "--rate", "50"],
        [
            r"\[tracker\] object at x=0 px, velocity None px/frame",
            r"\[tracker\] object at x=3 px, velocity 1.0 px/frame",
        ],
    ),
    "sensor_fusion.py": (
        ["--count", "3", "--rate", "50"],
        [r"fused: brightness \d+, nearest obstacle \d\.\d\d m", r"fused: brightness [1-9]\d, "],
    ),
    "fast_subscriber.py": (
        ["--count", "20", "--rate", "200", "--queue", "2", "--work", "3000"],
        [r"processed scan: nearest", r"published 20, processed (\d+), dropped at hand-off (\d+)"],
    ),
    "teleop.py": (
        ["--count", "3", "--rate", "50"],
        [
            r"cmd_vel: linear.x=\+0.50 angular.z=\+0.00",
            r"cmd_vel: linear.x=\+0.35 angular.z=\+0.71",
            r"cmd_vel: linear.x=\+0.00 angular.z=\+1.00",
        ],
    ),
    "lifecycle_camera.py": (
        ["--frames", "3"],
        [
            r"\[lifecycle_manager\] configure /camera",
            r"\[camera\] opened fake camera /dev/video0",
            r"\[lifecycle_manager\] activate /camera",
            r"\[viewer\] frame 0: 4x4 mono8",
            r"\[viewer\] frame 2: 4x4 mono8",
            r"\[lifecycle_manager\] deactivate /camera",
            r"\[camera\] released /dev/video0",
            r"\[lifecycle_manager\] shutdown /camera",
        ],
    ),
    "tf_laser.py": (
        ["--count", "3"],
        [
            r"\[consumer\] scan 0: 5 points in odom, the one ahead at x=2\.20 y=0\.00",
            r"\[consumer\] scan 1: 5 points in odom, the one ahead at x=2\.30 y=0\.00",
            r"\[consumer\] scan 2: 5 points in odom, the one ahead at x=2\.40 y=0\.00",
        ],
    ),
    "safety_monitor.py": (
        ["--rate", "50"],
        [
            r"nearest obstacle 1.00 m",
            r"nearest obstacle 0.20 m",
            r"COLLISION WARNING!",
            r"EMERGENCY STOP engaged",
        ],
    ),
}


@dataclass
class Finished:
    returncode: int
    stdout: str
    stderr: str
    seconds: float


#: the scripts also run on Zenoh (topics, QoS, services, blocking client, actions, custom types):
#: a subset, because every Zenoh process costs a session's start and the suite must stay fast
ZENOH_SCRIPTS = [
    "string_pubsub.py",
    "sensor_publisher_qos.py",
    "add_two_ints_sync_client.py",
    "fibonacci_cancel.py",
    "navigation_server.py",
]


def _run_all(extra: list[str], scripts: list[str]) -> dict[str, Finished]:
    started = {}
    for domain, script in enumerate(scripts):
        args = CASES[script][0]
        # a domain per script: on one Zenoh router, the scripts' topics must not meet
        env = {**os.environ, "PYTHONUNBUFFERED": "1", "ROS_DOMAIN_ID": str(domain)}
        process = subprocess.Popen(
            [sys.executable, str(EXAMPLES / script), *args, *extra],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            cwd=EXAMPLES.parent,
        )
        started[script] = (process, time.monotonic())
    finished = {}
    deadline = time.monotonic() + TIMEOUT
    for script, (process, t0) in started.items():
        try:
            out, err = process.communicate(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            process.kill()
            out, err = process.communicate()
            err += f"\n(killed after {TIMEOUT} s)"
        finished[script] = Finished(process.returncode, out, err, time.monotonic() - t0)
    return finished


@pytest.fixture(scope="module")
def memory_runs() -> dict[str, Finished]:
    return _run_all([], list(CASES))


@pytest.fixture(scope="module")
def zenoh_runs(zenoh_router: str) -> dict[str, Finished]:
    return _run_all(["--zenoh", "--router", zenoh_router], ZENOH_SCRIPTS)


def _check(script: str, run: Finished) -> list[re.Match[str]]:
    assert run.returncode == 0, f"{script} failed:\n{run.stdout}\n{run.stderr}"
    lines = run.stdout.splitlines()
    matches = []
    position = 0
    for pattern in CASES[script][1]:
        regex = re.compile(pattern)
        for i in range(position, len(lines)):
            found = regex.search(lines[i])
            if found:
                matches.append(found)
                position = i + 1
                break
        else:
            pytest.fail(f"{script}: no line matching {pattern!r} (in order) in:\n{run.stdout}")
    assert "Traceback" not in run.stderr, run.stderr
    return matches


def test_every_example_is_covered() -> None:
    scripts = {p.name for p in EXAMPLES.glob("*.py") if not p.name.startswith("_")}
    assert scripts == set(CASES)


@pytest.mark.parametrize("script", list(CASES))
def test_example_on_memory(script: str, memory_runs: dict[str, Finished]) -> None:
    matches = _check(script, memory_runs[script])
    if script == "fast_subscriber.py":
        processed, dropped = (int(g) for g in matches[-1].groups())
        assert processed >= 1 and dropped >= 1 and processed + dropped == 20


@pytest.mark.skipif(zenoh_available() is not None, reason=str(zenoh_available()))
@pytest.mark.parametrize("script", ZENOH_SCRIPTS)
def test_example_on_zenoh(script: str, zenoh_runs: dict[str, Finished]) -> None:
    _check(script, zenoh_runs[script])
