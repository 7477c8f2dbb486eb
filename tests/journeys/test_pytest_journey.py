"""A pytest-asyncio user: their own suite in strict mode, run by ``python -m pytest`` in their
own folder, once with no fixtures at all and once with the plugin's."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

NO_FIXTURES = """
import pytest
from aiorobo import Node
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String


@pytest.mark.asyncio
async def test_talker_reaches_listener():
    async with Node("talker") as talker, Node("listener") as listener:
        sub = listener.create_subscription(String, "chatter")
        pub = talker.create_publisher(String, "chatter")
        await pub.publish(String(data="hi"))
        assert (await sub.receive()).data == "hi"


@pytest.mark.asyncio
async def test_each_test_has_a_fresh_graph():
    async with Node("talker") as node:
        assert node.graph.node_names() == ["/talker"]


@pytest.mark.asyncio
async def test_service():
    async with Node("server") as node:
        @node.service(AddTwoInts, "add_two_ints")
        async def add(request):
            return AddTwoInts.Response(sum=request.a + request.b)

        client = node.create_client(AddTwoInts, "add_two_ints")
        assert (await client.call(AddTwoInts.Request(a=2, b=3), timeout=5)).sum == 5
"""

WITH_FIXTURES = """
import pytest
from aiorobo.testing import collect_messages, next_message
from interfaces.std_msgs.msg import String


@pytest.mark.asyncio
async def test_with_fixtures(make_node, robo_context, virtual_clock):
    async with make_node("talker") as talker, make_node("listener") as listener:
        assert talker.clock is virtual_clock
        sub = listener.create_subscription(String, "chatter")
        pub = talker.create_publisher(String, "chatter")
        await pub.publish(String(data="one"))
        assert (await next_message(sub)).data == "one"
        for n in range(3):
            await pub.publish(String(data=str(n)))
        assert [m.data for m in await collect_messages(sub, 3)] == ["0", "1", "2"]
"""

CONFIG = """
[pytest]
asyncio_mode = strict
asyncio_default_fixture_loop_scope = function
"""


def _run_suite(folder: Path, source: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    folder.mkdir()
    (folder / "pytest.ini").write_text(CONFIG)
    (folder / "test_robot.py").write_text(source)
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_strict_mode_suite_without_fixtures(tmp_path: Path, user_env: dict[str, str]) -> None:
    done = _run_suite(tmp_path / "suite", NO_FIXTURES, user_env)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "3 passed" in done.stdout


def test_strict_mode_suite_with_the_plugins_fixtures(
    tmp_path: Path, user_env: dict[str, str]
) -> None:
    done = _run_suite(tmp_path / "suite", WITH_FIXTURES, user_env)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "1 passed" in done.stdout
