"""The pytest plugin, run on sample user suites with pytester (strict, auto and anyio modes)."""

from __future__ import annotations

import textwrap

import pytest

pytest_plugins = ["pytester"]

USER_TESTS = """
import anyio
import pytest
from interfaces.std_msgs.msg import String
from interfaces.example_interfaces.srv import AddTwoInts
from aiorobo.testing import next_message, collect_messages, assert_service_answers

MARK

async def test_talker_listener(make_node, robo_context):
    async with make_node("talker") as talker, make_node("listener") as listener:
        assert talker.context is robo_context and listener.context is robo_context
        pub = talker.create_publisher(String, "chatter")
        sub = listener.create_subscription(String, "chatter")
        await pub.publish(String(data="hi"))
        assert (await next_message(sub)).data == "hi"
        for n in range(3):
            await pub.publish(String(data=str(n)))
        assert [m.data for m in await collect_messages(sub, 3)] == ["0", "1", "2"]

async def test_service(node_factory):
    async with node_factory("server") as node:
        @node.service(AddTwoInts, "add_two_ints")
        async def add(request):
            return AddTwoInts.Response(sum=request.a + request.b)
        client = node.create_client(AddTwoInts, "add_two_ints")
        response = await assert_service_answers(client, AddTwoInts.Request(a=2, b=3))
        assert response.sum == 5

async def test_virtual_clock(make_node, virtual_clock):
    async with make_node("ticker") as node:
        assert node.clock is virtual_clock
        ticks = []
        async def count():
            async for n in node.rate(10.0):
                ticks.append(n)
        async with anyio.create_task_group() as tg:
            tg.start_soon(count)
            await virtual_clock.advance(1.0)
            tg.cancel_scope.cancel()
        assert ticks == list(range(11))

LEAKED = []

async def test_a_started_node_left_open(make_node, robo_context):
    node = await make_node("leaky").start() if START else make_node("leaky")
    LEAKED.append((robo_context, node))
    if not START:
        await node.__aenter__()

async def test_next_test_is_isolated(robo_context):
    for old_context, old_node in LEAKED:
        assert old_context.closed and not old_node.running
    assert LEAKED
    assert robo_context is not old_context and robo_context.nodes == []
"""


def _user_file(mark: str, start: bool) -> str:
    return USER_TESTS.replace("MARK", mark) + f"\nSTART = {start}\n"


ANYIO_HEADER = textwrap.dedent(
    """
    pytestmark = pytest.mark.anyio

    @pytest.fixture(params=["asyncio", "trio"])
    def anyio_backend(request):
        return request.param
    """
)


def _ini(pytester: pytest.Pytester, mode: str) -> None:
    pytester.makeini(
        f"[pytest]\nasyncio_mode = {mode}\nasyncio_default_fixture_loop_scope = function\n"
        "addopts = -p no:cacheprovider\n"
    )


FAILING = """
import pytest
from interfaces.std_msgs.msg import String
from interfaces.example_interfaces.srv import AddTwoInts
from aiorobo.testing import next_message, collect_messages, assert_service_answers

@pytest.mark.asyncio
async def test_nobody_publishes(make_node):
    async with make_node("listener") as node:
        sub = node.create_subscription(String, "chatter")
        await next_message(sub, timeout=0.2)

@pytest.mark.asyncio
async def test_too_few(make_node):
    async with make_node("n") as node:
        pub = node.create_publisher(String, "chatter")
        sub = node.create_subscription(String, "chatter")
        await pub.publish(String(data="one"))
        await collect_messages(sub, 3, timeout=0.2)

@pytest.mark.asyncio
async def test_no_server(make_node):
    async with make_node("n") as node:
        client = node.create_client(AddTwoInts, "add_two_ints")
        await assert_service_answers(client, timeout=0.2)
"""


NO_FIXTURES = """
import pytest
from interfaces.std_msgs.msg import String
from aiorobo import Node
from aiorobo._context import default_context

SEEN = []

MARK
async def test_first_leaves_a_node_running():
    node = await Node("talker").start()
    node.create_publisher(String, "chatter")
    SEEN.append(default_context())
    assert "/talker" in node.graph.node_names()

MARK
async def test_second_gets_a_fresh_default_context():
    ctx = default_context()
    assert ctx is not SEEN[0]
    assert ctx.nodes == []
    async with Node("listener") as node:
        assert node.graph.node_names() == ["/listener"]
        assert node.create_subscription(String, "chatter").publisher_count == 0
"""


TRANSPORTS = """
import pytest
from interfaces.std_msgs.msg import String
from aiorobo.testing import next_message

@pytest.mark.asyncio
@pytest.mark.aiorobo_transports("memory", "memory+cdr", "zenoh")
async def test_everywhere(make_node, robo_transport):
    async with make_node("n") as node:
        assert node.context.transport.name == robo_transport.split("+")[0] or robo_transport
        pub = node.create_publisher(String, "chatter")
        sub = node.create_subscription(String, "chatter")
        await sub.wait_for_publishers(timeout=5)
        await pub.publish(String(data="x"))
        assert (await next_message(sub, timeout=5)).data == "x"
"""


def _run(pytester: pytest.Pytester, mode: str) -> pytest.RunResult:
    """One pytest run of every sample file (one subprocess per mode keeps this fast)."""
    _ini(pytester, mode)
    mark = "pytestmark = pytest.mark.asyncio" if mode == "strict" else ""
    pytester.makepyfile(
        test_user=_user_file(mark, True),
        # trio has no Node.start(): there the leaked node is entered and never exited
        test_user_anyio=_user_file(ANYIO_HEADER, False),
        test_failing=FAILING,
        test_plain=NO_FIXTURES.replace("MARK", "@pytest.mark.asyncio" if mode == "strict" else ""),
        test_transports=TRANSPORTS,
    )
    return pytester.runpytest_subprocess("-v", "-rs", "-W", "error::RuntimeWarning")


def _check_outcomes(result: pytest.RunResult) -> None:
    from aiorobo.pytest_plugin import zenoh_available

    zenoh = zenoh_available() is None
    # 5 pytest-asyncio + 10 anyio (asyncio and trio) + 2 plain + 2 or 3 transports
    result.assert_outcomes(passed=19 + zenoh, failed=3, skipped=0 if zenoh else 1)
    result.stdout.fnmatch_lines(
        [
            "*test_plain.py::test_second_gets_a_fresh_default_context PASSED*",
            "*test_transports.py::test_everywhere?memory+cdr? PASSED*",
            "*test_user.py::test_a_started_node_left_open PASSED*",
            "*test_user.py::test_next_test_is_isolated PASSED*",
            "*test_user_anyio.py::test_next_test_is_isolated?trio? PASSED*",
        ],
        consecutive=False,
    )
    result.stdout.fnmatch_lines(
        [
            "*AssertionError: no message on /chatter within 0.2 s; publishers: 0",
            "*AssertionError: got 1 of 3 messages on /chatter within 0.2 s; publishers: 1;"
            " dropped: 0",
            "*AssertionError: service /add_two_ints did not answer: no server for service "
            "/add_two_ints appeared within 0.2 s (servers: 0)",
        ],
        consecutive=False,
    )
    if not zenoh:
        result.stdout.fnmatch_lines(["*the zenoh transport is not available*"])


def test_sample_suite_in_strict_mode(pytester: pytest.Pytester) -> None:
    _check_outcomes(_run(pytester, "strict"))


def test_sample_suite_in_auto_mode(pytester: pytest.Pytester) -> None:
    _check_outcomes(_run(pytester, "auto"))
