"""aiorobo.blocking: topics, services and actions from synchronous code; clean shutdown."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Iterator

import anyio
import pytest

import aiorobo
from aiorobo import blocking
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String


@pytest.fixture
def runtime() -> Iterator[None]:
    yield
    blocking.shutdown()


def test_publish_and_receive_with_timeouts(runtime: None) -> None:
    with blocking.open_node("talker") as talker, blocking.open_node("listener") as listener:
        sub = listener.create_subscription(String, "chatter")
        pub = talker.create_publisher(String, "chatter")
        assert pub.wait_for_subscribers(timeout=1.0)
        pub.publish(String(data="hi"))
        assert sub.receive(timeout=1.0).data == "hi"
        for n in range(3):
            pub.publish(String(data=str(n)))
        assert [m.data for m in sub.messages(count=3, timeout=1.0)] == ["0", "1", "2"]
        with pytest.raises(TimeoutError, match=r"no message on /chatter within 0.1 s"):
            sub.receive(timeout=0.1)
    assert talker.node.running is False and listener.node.running is False


def test_service_server_and_client(runtime: None) -> None:
    with blocking.open_node("server") as server, blocking.open_node("client") as client_node:
        server.create_service(
            AddTwoInts, "add_two_ints", lambda r: AddTwoInts.Response(sum=r.a + r.b)
        )
        client = client_node.create_client(AddTwoInts, "add_two_ints")
        assert client.wait_for_service(timeout=1.0)
        assert client.call(AddTwoInts.Request(a=5, b=7), timeout=1.0).sum == 12
        missing = client_node.create_client(AddTwoInts, "nobody")
        with pytest.raises(aiorobo.ServiceUnavailable):
            missing.call(AddTwoInts.Request(), timeout=0.1)


async def fibonacci(goal):  # type: ignore[no-untyped-def]
    seq = [0, 1]
    for i in range(1, goal.order):
        seq.append(seq[i] + seq[i - 1])
        yield Fibonacci.Feedback(partial_sequence=seq)
        await anyio.sleep(0.01)
    yield Fibonacci.Result(sequence=seq)


async def slow(goal):  # type: ignore[no-untyped-def]
    yield Fibonacci.Feedback(partial_sequence=[0])
    await anyio.sleep_forever()
    yield Fibonacci.Result()


def test_action_goal_with_feedback_result_and_cancel(runtime: None) -> None:
    with blocking.open_node("server") as server, blocking.open_node("client") as client_node:
        server.create_action_server(Fibonacci, "fibonacci", fibonacci)
        server.create_action_server(Fibonacci, "slow", slow)
        action = client_node.create_action_client(Fibonacci, "fibonacci")
        assert action.wait_for_server(timeout=1.0)
        seen: list[list[int]] = []
        result = action.send_goal(
            Fibonacci.Goal(order=5), feedback=lambda f: seen.append(f.partial_sequence.tolist())
        )
        assert result.sequence.tolist() == [0, 1, 1, 2, 3, 5]
        assert seen[-1] == [0, 1, 1, 2, 3, 5] and len(seen) == 4
        slow_client = client_node.create_action_client(Fibonacci, "slow")
        with pytest.raises(TimeoutError):
            slow_client.send_goal(Fibonacci.Goal(order=1), timeout=0.2)
        goal = slow_client.send_goal_async(Fibonacci.Goal(order=1))
        assert next(goal.feedback(timeout=1.0)).partial_sequence.tolist() == [0]
        assert goal.cancel(timeout=1.0).return_code == 0
        with pytest.raises(aiorobo.GoalCanceled):
            goal.result(timeout=1.0)


def test_shutdown_closes_nodes_and_stops_the_thread(runtime: None) -> None:
    before = threading.active_count()
    node = blocking.open_node("left_open")
    assert threading.active_count() == before + 1
    blocking.shutdown()
    assert not node.node.running
    assert threading.active_count() == before
    with blocking.open_node("again") as again:  # a new loop starts on demand
        assert again.node.running


SCRIPT = textwrap.dedent(
    """
    import sys
    from interfaces.std_msgs.msg import String
    from aiorobo.blocking import open_node

    node = open_node("script")
    sub = node.create_subscription(String, "chatter")
    if sys.argv[1] == "interrupt":
        print("waiting", flush=True)
        try:
            sub.receive()  # no timeout: only Ctrl-C ends this
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            node.close()
            raise
    print("exiting without closing", flush=True)
    """
)


@pytest.mark.parametrize("mode", ["interrupt", "atexit"])
def test_scripts_end_cleanly(mode: str) -> None:
    process = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    try:
        if mode == "interrupt":
            assert process.stdout is not None
            assert process.stdout.readline().strip() == "waiting"
            time.sleep(0.1)
            process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=60)  # generous: Python starts slowly under load
    finally:
        process.kill()
    if mode == "interrupt":
        assert "interrupted" in out
        assert process.returncode != 0 and "KeyboardInterrupt" in err
    else:
        assert process.returncode == 0, err
        assert "exiting without closing" in out and err == ""


def test_run_reaches_any_async_api(runtime: None) -> None:
    ctx = aiorobo.Context()
    with blocking.open_node("n", context=ctx) as node:
        assert node.node.context is ctx
    blocking.run(ctx.aclose)
    assert ctx.closed
