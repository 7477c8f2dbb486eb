"""Types learned from the graph, the user's own packages, and a session without a router.

The peer that has the type is a raw zenoh-python process in rmw_zenoh's format
(``rmw_peer.py``: tokens, attachments, and rcl's ``get_type_description`` service); the
echoing process is ``aiorobo topic echo`` in a subprocess, which does not have the type.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import anyio
import pytest

from aiorobo import Context, Node, TransportError, get_interface_from_graph
from aiorobo.testing.processes import free_port
from interfaces.geometry_msgs.msg import PoseStamped
from interfaces.type_description_interfaces.srv import GetTypeDescription
from tests.zenoh.zenoh_helpers import zenoh_options

pytestmark = pytest.mark.anyio
HERE = Path(__file__).parent
DOMAIN = 0
WAIT = 20.0


def _env(router: str) -> dict[str, str]:
    env = dict(os.environ, AIOROBO_TRANSPORT="zenoh", AIOROBO_CONNECT=router)
    for key in ("ZENOH_CONFIG_OVERRIDE", "ZENOH_SESSION_CONFIG_URI", "AIOROBO_INTERFACE_PATH"):
        env.pop(key, None)
    return env


@pytest.fixture
def rmw_peer(router: str, request: pytest.FixtureRequest) -> Iterator[None]:
    args = [sys.executable, str(HERE / "rmw_peer.py"), router, str(DOMAIN)]
    if getattr(request, "param", True):
        args.append("--describe")
    proc = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        yield
    finally:
        proc.communicate(timeout=10)


def _echo(
    router: str, *args: str, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "aiorobo.cli", *args],
        capture_output=True,
        text=True,
        timeout=60,
        env=env or _env(router),
    )


def test_topic_echo_builds_a_type_it_lacks_from_an_rmw_peer_description(
    router: str, rmw_peer: None
) -> None:
    result = _echo(router, "topic", "echo", "/readings", "--once", "--timeout", "15")
    assert result.returncode == 0, result.stderr
    assert "value: " in result.stdout and "label: reading " in result.stdout


def test_topic_hz_decodes_a_type_it_lacks_with_the_publishers_description(
    router: str, rmw_peer: None
) -> None:
    result = _echo(router, "topic", "hz", "/readings", "--count", "5", "--timeout", "15")
    assert result.returncode == 0, result.stderr
    assert "zt_pkg/msg/Reading is unknown here: built from the description" in result.stderr
    assert "summary: 5 messages" in result.stdout and "average rate: " in result.stdout


@pytest.mark.parametrize("rmw_peer", [False], indirect=True)
def test_topic_bw_without_a_description_counts_raw_messages(router: str, rmw_peer: None) -> None:
    result = _echo(router, "topic", "bw", "/readings", "--count", "5", "--timeout", "15")
    assert result.returncode == 0, result.stderr
    assert "no publisher describes it: counting raw messages" in result.stderr
    assert "summary: 5 messages" in result.stdout and "Message size mean: " in result.stdout


@pytest.mark.parametrize("rmw_peer", [False], indirect=True)
def test_interfaces_option_and_path_variable_decode_a_users_type(
    router: str, rmw_peer: None, tmp_path: Path
) -> None:
    folder = tmp_path / "zt_pkg" / "msg"
    folder.mkdir(parents=True)
    (folder / "Reading.msg").write_text("# a reading\nfloat64 value\nstring label\n")
    unknown = _echo(router, "topic", "echo", "/readings", "--once", "--timeout", "10")
    assert unknown.returncode == 2 and "zt_pkg/msg/Reading" in unknown.stderr
    args = ("topic", "echo", "/readings", "--once", "--timeout", "15")
    given = _echo(router, "--interfaces", str(tmp_path), *args)
    assert given.returncode == 0, given.stderr
    assert "label: reading " in given.stdout
    env = dict(_env(router), AIOROBO_INTERFACE_PATH=str(tmp_path))
    from_env = _echo(router, *args, env=env)
    assert from_env.returncode == 0, from_env.stderr
    assert "label: reading " in from_env.stdout
    bad = _echo(router, "--interfaces", str(tmp_path / "nowhere"), *args)
    assert bad.returncode == 2 and "cannot load the interfaces" in bad.stderr


async def test_every_node_describes_its_types_as_rcl_does(router: str) -> None:
    options = zenoh_options(router)
    async with (
        Context("zenoh", **options) as a,
        Context("zenoh", **options) as b,
        Node("talker", context=a) as talker,
        Node("asker", context=b) as asker,
    ):
        talker.create_publisher(PoseStamped, "pose", qos=10)
        client = asker.create_client(GetTypeDescription, "/talker/get_type_description")
        name = "geometry_msgs/msg/PoseStamped"
        request = GetTypeDescription.Request(type_name=name, type_hash=PoseStamped.__ros_hash__)
        with anyio.fail_after(WAIT):
            response = await client.call(request, timeout=WAIT)
        assert response.successful, response.failure_reason
        assert response.type_description.type_description.type_name == name
        referenced = [t.type_name for t in response.type_description.referenced_type_descriptions]
        assert referenced == sorted(referenced) and "std_msgs/msg/Header" in referenced
        sources = {s.type_name: s for s in response.type_sources}
        assert sources[name].encoding == "msg" and "Pose pose" in sources[name].raw_file_contents
        wrong = await client.call(
            GetTypeDescription.Request(type_name=name, type_hash="RIHS01_" + "0" * 64)
        )
        assert not wrong.successful and "hash" in wrong.failure_reason
        other = await client.call(GetTypeDescription.Request(type_name="std_msgs/msg/String"))
        assert not other.successful
        # a known type needs no question; the graph path is the same call
        assert await get_interface_from_graph(asker, name) is PoseStamped


def test_a_session_without_router_says_so_once_and_require_router_fails_fast() -> None:
    port = free_port()
    script = (
        "import anyio\n"
        "from aiorobo import Context, Node\n"
        "async def main():\n"
        f"    ctx = Context('zenoh', connect=['tcp/127.0.0.1:{port}'])\n"
        "    async with ctx, Node('alone', context=ctx) as node:\n"
        "        print('connected', node.graph.connected, flush=True)\n"
        "        with anyio.fail_after(20):\n"
        "            while not ctx.transport.lonely_warned:\n"
        "                await anyio.sleep(0.05)\n"
        "anyio.run(main)\n"
    )
    env = _env("")
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60, env=env
    )
    assert result.returncode == 0, result.stderr
    assert "connected False" in result.stdout
    line = f"no Zenoh router at tcp/127.0.0.1:{port}: this process sees only itself"
    assert result.stderr.count(line) == 1, result.stderr


async def test_require_router_raises_a_transport_error_naming_the_endpoint() -> None:
    where = f"tcp/127.0.0.1:{free_port()}"
    context = Context("zenoh", connect=[where], require_router=True, router_timeout=0.5)
    with pytest.raises(TransportError, match=f"no Zenoh router at {where}"):
        await context.start()


def test_cli_error_names_the_endpoint_of_zenoh_config_override() -> None:
    where = f"tcp/127.0.0.1:{free_port()}"
    env = _env("")
    env.pop("AIOROBO_CONNECT")
    env["ZENOH_CONFIG_OVERRIDE"] = f'connect/endpoints=["{where}"]'
    result = subprocess.run(
        [sys.executable, "-m", "aiorobo.cli", "topic", "list"],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )
    assert result.returncode == 2
    assert where in result.stderr and "7447" not in result.stderr


def test_bag_record_of_a_type_it_lacks_carries_the_full_schema(
    router: str, rmw_peer: None, tmp_path: Path
) -> None:
    import signal
    import time

    from mcap.reader import make_reader

    out = tmp_path / "bag"
    proc = subprocess.Popen(
        [sys.executable, "-m", "aiorobo.cli", "bag", "record", "/readings", "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(router),
    )
    try:
        deadline = time.monotonic() + WAIT
        while time.monotonic() < deadline:  # until the recorder has written the schema
            files = list(out.glob("*.mcap"))
            if files and b"float64 value" in files[0].read_bytes():
                break
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    with open(next(out.glob("*.mcap")), "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    (schema,) = summary.schemas.values()
    assert (schema.name, schema.encoding) == ("zt_pkg/msg/Reading", "ros2msg")
    assert schema.data.decode() == "# a reading\nfloat64 value\nstring label\n"
    assert summary.statistics is not None and summary.statistics.message_count > 0


def test_service_call_of_a_users_type_it_lacks_asks_the_server(router: str, tmp_path: Path) -> None:
    folder = tmp_path / "zt_srvs" / "srv"
    folder.mkdir(parents=True)
    (folder / "Scale.srv").write_text("float64 x\n---\nfloat64 y\n")
    script = (
        "import sys, anyio\n"
        "from aiorobo import Context, Node, load_interfaces\n"
        f"Scale = load_interfaces({str(tmp_path)!r})['zt_srvs/srv/Scale']\n"
        "async def main():\n"
        f"    ctx = Context('zenoh', connect=[{router!r}], listen=['tcp/127.0.0.1:0'])\n"
        "    async with ctx, Node('scaler', context=ctx) as node:\n"
        "        async def scale(request):\n"
        "            return Scale.Response(y=2 * request.x)\n"
        "        node.create_service(Scale, 'scale', scale)\n"
        "        print('ready', flush=True)\n"
        "        await anyio.to_thread.run_sync(sys.stdin.read)\n"
        "anyio.run(main)\n"
    )
    server = subprocess.Popen(
        [sys.executable, "-c", script], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert server.stdout is not None and server.stdout.readline().strip() == "ready"
        call = ["service", "call", "/scale", "zt_srvs/srv/Scale", "{x: 2.5}", "--timeout", "15"]
        result = _echo(router, *call)
        assert result.returncode == 0, result.stderr
        assert "y: 5.0" in result.stdout
    finally:
        server.communicate(timeout=10)


def test_topic_echo_finds_a_generated_package_on_pythonpath(router: str, tmp_path: Path) -> None:
    examples = HERE.parent.parent / "examples" / "my_robot_interfaces"
    generate = _echo(router, "interface", "generate", str(examples), "--out", str(tmp_path))
    assert generate.returncode == 0, generate.stderr
    env = dict(_env(router), PYTHONPATH=os.pathsep.join([str(tmp_path), *sys.path]))
    script = (
        "import sys, anyio\n"
        "from aiorobo import Context, Node\n"
        "from my_robot_interfaces.msg import RobotStatus\n"
        "async def main():\n"
        f"    ctx = Context('zenoh', connect=[{router!r}], listen=['tcp/127.0.0.1:0'])\n"
        "    node = Node('status', context=ctx, parameter_services=False)  # nothing to ask\n"
        "    async with ctx, node:\n"
        "        pub = node.create_publisher(RobotStatus, 'status', qos=10)\n"
        "        print('ready', flush=True)\n"
        "        async for _ in node.rate(20.0):\n"
        "            await pub.publish(RobotStatus())\n"
        "anyio.run(main)\n"
    )
    talker = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=env
    )
    try:
        assert talker.stdout is not None and talker.stdout.readline().strip() == "ready"
        result = _echo(router, "topic", "echo", "/status", "--once", "--timeout", "15", env=env)
        assert result.returncode == 0, result.stderr
        assert result.stdout.strip()
        plain = _echo(router, "topic", "echo", "/status", "--once", "--timeout", "15")
        assert plain.returncode == 2 and "my_robot_interfaces/msg/RobotStatus" in plain.stderr
    finally:
        talker.kill()
        talker.communicate()
