"""aiorobo.testing's helpers: wait_until, the process helpers and the Zenoh router helper."""

from __future__ import annotations

import socket
import subprocess
import sys
import textwrap

import anyio
import pytest

from aiorobo import Context, Node
from aiorobo.testing import next_message, wait_until
from aiorobo.testing.processes import (
    LineReader,
    free_port,
    interrupt_process,
    stop_process,
    wait_for_port,
)
from aiorobo.testing.zenoh_router import router_process, start_router, zenoh_options
from interfaces.std_msgs.msg import String


@pytest.mark.anyio
async def test_wait_until_returns_once_the_condition_holds() -> None:
    ticks: list[int] = []

    async def tick() -> None:
        for n in range(5):
            ticks.append(n)
            await anyio.lowlevel.checkpoint()

    async with anyio.create_task_group() as tg:
        tg.start_soon(tick)
        await wait_until(lambda: len(ticks) == 5)
    assert ticks == [0, 1, 2, 3, 4]


@pytest.mark.anyio
async def test_a_receive_that_timed_out_leaves_the_subscription_usable() -> None:
    async with Context() as ctx, Node("patient", context=ctx) as node:
        pub = node.create_publisher(String, "/later", qos=10)
        sub = node.create_subscription(String, "/later", qos=10)
        with pytest.raises(AssertionError, match="no message on /later"):
            await next_message(sub, timeout=0.01)
        async with anyio.create_task_group() as tg:
            tg.start_soon(pub.publish, String(data="at last"))  # once the receive below waits
            try:
                got = await next_message(sub, timeout=30.0)
            except anyio.get_cancelled_exc_class():  # (escaping, it would end the test quietly)
                pytest.fail("the receive was cancelled: the timed-out one's wait was reused")
        assert got.data == "at last"


@pytest.mark.anyio
async def test_wait_until_fails_readably() -> None:
    with pytest.raises(AssertionError, match=r"not true within 0.05 s: the door is open"):
        await wait_until(lambda: False, timeout=0.05, what="the door is open")


def _python(code: str, **options: object) -> subprocess.Popen[str]:
    return subprocess.Popen(  # type: ignore[call-overload, no-any-return]
        [sys.executable, "-c", textwrap.dedent(code)], text=True, **options
    )


def test_free_port_is_bindable_and_wait_for_port_sees_a_listener() -> None:
    port = free_port()
    with socket.socket() as server:
        server.bind(("127.0.0.1", port))
        server.listen()
        wait_for_port(port, timeout=5)


def test_wait_for_port_fails_early_when_the_process_exits() -> None:
    process = _python("print('bye')", stdout=subprocess.PIPE)
    with pytest.raises(RuntimeError, match=r"exited with 0 before listening.*bye"):
        wait_for_port(free_port(), process=process, timeout=60)


def test_stop_process_kills_what_ignores_sigterm() -> None:
    code = """
        import signal, time
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        print("ready", flush=True)
        time.sleep(600)
    """
    process = _python(code, stdout=subprocess.PIPE)
    LineReader(process).wait_for("ready", timeout=60)
    stop_process(process, timeout=0.5)
    assert process.returncode == -9


def test_interrupt_process_returns_what_it_printed() -> None:
    code = """
        import time
        try:
            print("ready", flush=True)
            time.sleep(600)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
    """
    process = _python(code, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert process.stdout is not None
    assert process.stdout.readline().strip() == "ready"
    out, _ = interrupt_process(process)
    assert out.strip() == "interrupted" and process.returncode == 0


def test_line_reader_fails_readably() -> None:
    process = _python("print('something else', flush=True)", stdout=subprocess.PIPE)
    try:
        with pytest.raises(AssertionError, match=r"no line starting with 'ready' within 0.2 s"):
            LineReader(process).wait_for("ready", timeout=0.2)
    finally:
        stop_process(process)


@pytest.mark.anyio
@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_router_process_carries_messages_between_two_sessions(anyio_backend: str) -> None:
    pytest.importorskip("zenoh")
    with router_process() as endpoint:
        options = zenoh_options(endpoint)
        assert options["config"] == {"scouting/multicast/enabled": False}
        async with (
            Context(**options) as a,
            Context(**options) as b,
            Node("talker", context=a) as talker,
            Node("listener", context=b) as listener,
        ):
            sub = listener.create_subscription(String, "helpers", qos=10)
            pub = talker.create_publisher(String, "helpers", qos=10)
            assert await pub.wait_for_subscribers(1, timeout=30)
            await pub.publish(String(data="through the router"))
            with anyio.fail_after(30):
                assert (await sub.receive()).data == "through the router"


def test_a_router_that_exits_is_a_clear_error_with_its_output() -> None:
    with pytest.raises(RuntimeError, match=r"exited with 2 .*router output: .*usage"):
        start_router(free_port(), "--no-such-option", timeout=60)
