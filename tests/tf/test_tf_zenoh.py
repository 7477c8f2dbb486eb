"""Across processes over Zenoh (a loopback router, multicast scouting off): three
`aiorobo tf static` processes (each argument form) and a listener that joins after they
published; `aiorobo tf echo` and `aiorobo tf frames` as subprocesses on the same graph."""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
import threading
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import anyio
import pytest

import aiorobo
from aiorobo import Node
from aiorobo.pytest_plugin import zenoh_available
from aiorobo.tf import Buffer, TransformBroadcaster, TransformListener, quaternion_from_euler
from interfaces.builtin_interfaces.msg import Time
from interfaces.geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from interfaces.std_msgs.msg import Header

pytestmark = [
    pytest.mark.anyio,
    pytest.mark.skipif(zenoh_available() is not None, reason=str(zenoh_available())),
]

DOMAIN = 117  # this module's graph does not meet other tests' on the shared router
COMMAND = [sys.executable, "-m", "aiorobo.cli"]
STATICS = {
    "laser": (["1", "2", "3", "1.5707963267948966", "0", "0", "base_link", "laser"],
              (1.0, 2.0, 3.0, *quaternion_from_euler(0.0, 0.0, math.pi / 2))),
    "camera": (["0", "0", "0.5", "0", "0", "0.7071067811865476", "0.7071067811865476",
                "base_link", "camera"], (0.0, 0.0, 0.5, 0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5))),
    "bumper": (["--x", "-0.5", "--roll", "0.25", "--frame-id", "base_link",
                "--child-frame-id", "bumper"],
               (-0.5, 0.0, 0.0, *quaternion_from_euler(0.25, 0.0, 0.0))),
}  # fmt: skip


@pytest.fixture(scope="module")
def anyio_backend() -> str:
    return "asyncio"  # separate processes: the loop flavour of this one does not matter


def cli_env(endpoint: str) -> dict[str, str]:
    env = dict(
        os.environ,
        AIOROBO_TRANSPORT="zenoh",
        AIOROBO_CONNECT=endpoint,
        ROS_DOMAIN_ID=str(DOMAIN),
        PYTHONUNBUFFERED="1",
    )
    env.pop("ZENOH_SESSION_CONFIG_URI", None)
    env.pop("ZENOH_CONFIG_OVERRIDE", None)
    return env


class Started:
    """A subprocess whose stderr is read by a thread, so that a line can be waited for."""

    def __init__(self, args: list[str], env: dict[str, str]) -> None:
        self.process = subprocess.Popen(
            [*COMMAND, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
        )
        self.lines: list[str] = []
        self.changed = threading.Condition()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        assert self.process.stderr is not None
        for line in self.process.stderr:
            with self.changed:
                self.lines.append(line)
                self.changed.notify_all()
        with self.changed:
            self.lines.append("")  # EOF marker
            self.changed.notify_all()

    def wait_for(self, text: str, timeout: float = 60.0) -> None:
        with self.changed:
            ok = self.changed.wait_for(
                lambda: any(text in line for line in self.lines) or "" in self.lines, timeout
            )
        if not ok or not any(text in line for line in self.lines):
            raise AssertionError(f"no {text!r} from {self.process.args}: {''.join(self.lines)}")  # type: ignore[str-bytes-safe]

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(2)  # SIGINT
        try:
            self.process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(timeout=5)
        self.reader.join(timeout=5)
        if self.process.stdout is not None:
            self.process.stdout.close()


@pytest.fixture(scope="module")
def statics(zenoh_router: str) -> Iterator[str]:
    """Three static_transform_publisher processes, all published before the tests run."""
    env = cli_env(zenoh_router)
    started = [Started(["tf", "static", *args], env) for args, _ in STATICS.values()]
    try:
        for process in started:
            process.wait_for("Spinning until stopped")
        yield zenoh_router
    finally:
        for process in started:
            process.stop()


def zenoh_context(endpoint: str) -> aiorobo.Context:
    return aiorobo.Context(
        transport="zenoh", domain_id=DOMAIN, connect=[endpoint], listen=["tcp/127.0.0.1:0"]
    )


async def test_a_late_listener_gets_the_frames_of_three_static_broadcasters(statics: str) -> None:
    async with zenoh_context(statics) as ctx, Node("late", context=ctx) as node:
        buffer = Buffer()
        TransformListener(node, buffer)
        for child, (_, expected) in STATICS.items():
            t = await buffer.lookup_transform("base_link", child, timeout=30.0)
            v, q = t.transform.translation, t.transform.rotation
            assert (v.x, v.y, v.z, q.x, q.y, q.z, q.w) == pytest.approx(expected, abs=1e-12)
        authorities = {row["frame"]: row["broadcaster"] for row in buffer.frames_table()}
    assert len(set(authorities.values())) == 3
    assert all(a.startswith("/static_transform_publisher_") for a in authorities.values())


def tf_stamped(sec: int, nanosec: int, x: float) -> TransformStamped:
    return TransformStamped(
        header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id="odom"),
        child_frame_id="base_link",
        transform=Transform(translation=Vector3(x=x), rotation=Quaternion()),
    )


async def test_echo_and_frames_as_subprocesses(statics: str, tmp_path: Path) -> None:
    env = cli_env(statics)
    results: dict[str, subprocess.CompletedProcess[bytes]] = {}
    async with (
        zenoh_context(statics) as ctx,
        Node("odometry", context=ctx) as node,
        anyio.create_task_group() as tg,
    ):
        broadcaster = TransformBroadcaster(node)

        async def publish() -> None:
            async for n in node.rate(50.0):
                now = node.clock.now_ns()
                await broadcaster.send_transform(tf_stamped(*divmod(now, 10**9), x=0.01 * n))

        async def run(name: str, args: list[str]) -> None:
            results[name] = await anyio.run_process(
                [*COMMAND, *args], env=env, check=False, stderr=subprocess.PIPE
            )

        tg.start_soon(publish)
        async with anyio.create_task_group() as commands:
            commands.start_soon(
                run, "echo", ["tf", "echo", "base_link", "laser", "-n", "2", "-r", "20"]
            )
            commands.start_soon(run, "echo_odom", ["tf", "echo", "odom", "laser", "-n", "1"])
            commands.start_soon(
                run, "dot", ["tf", "frames", "-o", str(tmp_path / "f.dot"), "--wait", "2"]
            )
            commands.start_soon(run, "mermaid", ["tf", "frames", "-f", "mermaid", "--wait", "2"])
            commands.start_soon(
                run, "yaml", ["tf", "frames", "-o", str(tmp_path / "f.yaml"), "--wait", "2"]
            )
        tg.cancel_scope.cancel()
    for name, result in results.items():
        assert result.returncode == 0, (name, result.stderr.decode())
    echo = results["echo"].stdout.decode()
    assert echo.count("- Translation: [1.000, 2.000, 3.000]") == 2
    assert re.search(r"- Rotation: in RPY \(degree\) \[-?0\.000, -?0\.000, 90\.000\]", echo)
    assert "- Matrix:" in echo
    assert "- Translation: [" in results["echo_odom"].stdout.decode()
    dot = (tmp_path / "f.dot").read_text()
    assert dot.startswith("digraph frames {")
    for child in ("laser", "camera", "bumper"):
        assert f'"base_link" -> "{child}"' in dot
    assert '"odom" -> "base_link"' in dot and "Average rate: " in dot
    assert "Broadcaster: /static_transform_publisher_" in dot and "Broadcaster: /odometry" in dot
    mermaid = results["mermaid"].stdout.decode()
    assert mermaid.startswith("flowchart TD") and "-->|" in mermaid
    if shutil.which("dot"):  # Graphviz (apt-get install graphviz): SVG like aiorobo graph
        svg = await anyio.run_process(
            [*COMMAND, "tf", "frames", "-o", str(tmp_path / "f.svg"), "--wait", "1"],
            env=env,
            check=False,
        )
        assert svg.returncode == 0 and b"<svg" in (tmp_path / "f.svg").read_bytes()
    yaml_text = (tmp_path / "f.yaml").read_text()
    assert "laser: \n  parent: 'base_link'\n" in yaml_text
    assert "base_link: \n  parent: 'odom'\n  broadcaster: '/odometry'\n" in yaml_text


def test_cli_bad_input_is_one_clear_line(statics: str) -> None:
    env = cli_env(statics)
    cases = {
        ("tf", "static", "1", "2", "three", "0", "0", "0", "a", "b"): "not a number",
        ("tf", "static", "1", "2", "3", "a", "b"): "5 arguments",
        ("tf", "static", "--x", "1", "--frame-id", "a"): "--child-frame-id are required",
        ("tf", "static", "0", "0", "0", "0", "0", "0", "0", "a", "b"): "cannot be normalized",
        ("tf", "echo", "odom", "nowhere", "--timeout", "0.5"): "no transform odom -> nowhere",
        ("tf", "frames", "-f", "pdf"): "unknown format 'pdf'",
    }

    def run(args: tuple[str, ...]) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [*COMMAND, *args], capture_output=True, text=True, env=env, timeout=60
        )

    with ThreadPoolExecutor(max_workers=len(cases)) as pool:
        results = dict(zip(cases, pool.map(run, cases), strict=True))
    for args, text in cases.items():
        result = results[args]
        assert result.returncode in (1, 2), (args, result.stderr)
        assert text in result.stderr and "Traceback" not in result.stderr, (args, result.stderr)


async def test_tf_and_tf_static_are_on_the_wire_as_tf2_ros_puts_them(statics: str) -> None:
    """rmw_zenoh's keys and liveliness tokens, with tf2_ros's QoS: /tf publishers and
    listeners depth 100; /tf_static publishers transient local depth 1, listeners transient
    local depth 100 (read with a raw Zenoh session, not through aiorobo)."""
    import zenoh

    from aiorobo.testing import wait_until
    from aiorobo.transport.zenoh._config import session_config
    from interfaces.tf2_msgs.msg import TFMessage

    tf_type = f"tf2_msgs::msg::dds_::TFMessage_/{aiorobo.type_hash(TFMessage)}"
    samples: list[bytes] = []
    tokens: list[str] = []
    arrived = threading.Event()

    def on_sample(sample: zenoh.Sample) -> None:
        samples.append(bytes(sample.payload.to_bytes()))
        arrived.set()

    def on_token(sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            tokens.append(str(sample.key_expr))

    def qos_of(kind: str, node_name: str, topic: str) -> list[str]:
        return [
            token.rsplit("/", 1)[1]
            for token in list(tokens)
            if f"/{kind}/%/%/{node_name}/%{topic}/{tf_type}/" in token
        ]

    def statics_published() -> list[str]:
        return [t for t in list(tokens) if "/MP/" in t and f"/%tf_static/{tf_type}/" in t]

    session = zenoh.open(session_config(connect=[statics]))
    try:
        raw = session.declare_subscriber(f"{DOMAIN}/tf/{tf_type}", on_sample)
        watch = session.liveliness().declare_subscriber(
            f"@ros2_lv/{DOMAIN}/**", on_token, history=True
        )
        async with (
            zenoh_context(statics) as ctx,
            Node("wire", context=ctx) as node,
        ):
            TransformListener(node, Buffer())
            broadcaster = TransformBroadcaster(node)
            await broadcaster.publisher.wait_for_subscribers(1, timeout=30)
            sent = TFMessage(transforms=[tf_stamped(5, 6, 1.5)])
            with anyio.fail_after(30):
                while not arrived.is_set():  # until the router routes to the raw subscriber
                    await broadcaster.send_transform(sent.transforms[0])
                    await anyio.to_thread.run_sync(arrived.wait, 0.2)
            await wait_until(
                lambda: (
                    len(qos_of("M", "wire", "tf")) == 0  # (no such kind: a sanity check)
                    and qos_of("MS", "wire", "tf_static")
                    and qos_of("MP", "wire", "tf")
                    and len(statics_published()) == 3
                ),
                what="the tokens of the wire node and of the three static publishers",
            )
        watch.undeclare()
        raw.undeclare()
    finally:
        session.close()
    assert aiorobo.deserialize(samples[0], TFMessage) == sent
    assert qos_of("MP", "wire", "tf") == ["::,100:,:,:,,"]
    assert qos_of("MS", "wire", "tf") == ["::,100:,:,:,,"]
    assert qos_of("MS", "wire", "tf_static") == [":1:,100:,:,:,,"]
    assert len(statics_published()) == 3  # the three static_transform_publisher processes
    assert all(token.endswith("/:1:,1:,:,:,,") for token in statics_published())
