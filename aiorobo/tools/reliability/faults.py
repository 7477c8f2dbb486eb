"""Fault injection on Zenoh: kill -9 of a publisher, a subscriber, a service server in the middle
of a request, an action server in the middle of a goal, and the router, during traffic.

Each ``fault_*`` coroutine runs one scenario against a loopback router and child processes
(``python -m aiorobo.tools.reliability peer ROLE ENDPOINT``) and returns a :class:`FaultOutcome`
saying whether everything that survived kept working. Every child is stopped by its scenario.
"""

from __future__ import annotations

import dataclasses
import signal
import subprocess
import sys
import time
from collections.abc import Awaitable, Callable
from typing import Any

import anyio

from aiorobo import AioroboError, Context, Node, ServiceUnavailable
from aiorobo.qos import History, QoS
from aiorobo.testing.processes import free_port, stop_process
from aiorobo.testing.zenoh_router import router_environment, start_router, zenoh_options

__all__ = ["FAULTS", "FaultOutcome", "run_faults", "run_peer"]

KEEP_ALL = QoS(depth=100, history=History.KEEP_ALL)
WAIT = 5.0


@dataclasses.dataclass
class FaultOutcome:
    """One injected fault and what followed."""

    name: str
    survived: bool
    detail: str


def start_peer(role: str, endpoint: str) -> subprocess.Popen[str]:
    """A child process in ``role`` (talker, listener, server); waits for its ready line."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "aiorobo.tools.reliability", "peer", role, endpoint],
        stdout=subprocess.PIPE,
        text=True,
        env=router_environment(),
    )
    assert proc.stdout is not None
    if not proc.stdout.readline().startswith("ready"):
        stop_process(proc)
        raise RuntimeError(f"peer {role} did not start")
    return proc


async def run_peer(role: str, endpoint: str, lifetime: float = 60.0) -> None:
    """The body of a child process: ``talker`` (KEEP_ALL String on /f/chatter at 200 Hz),
    ``listener`` (reads /f/chatter), ``server`` (/f/slow answers after 30 s, /f/fib runs a
    goal for 30 s). It exits by itself after ``lifetime`` s."""
    from interfaces.action_tutorials_interfaces.action import Fibonacci
    from interfaces.example_interfaces.srv import AddTwoInts
    from interfaces.std_msgs.msg import String

    async def slow(request: Any) -> Any:
        await anyio.sleep(30)
        return AddTwoInts.Response(sum=0)

    async def fib(goal: Any) -> Any:
        for _ in range(300):
            yield Fibonacci.Feedback(partial_sequence=[0, 1])
            await anyio.sleep(0.1)
        yield Fibonacci.Result(sequence=[0, 1])

    with anyio.move_on_after(lifetime):
        async with Context(**zenoh_options(endpoint)) as ctx, Node(role, context=ctx) as node:
            if role == "talker":
                pub = node.create_publisher(String, "/f/chatter", qos=KEEP_ALL)
                print("ready", flush=True)
                async for _ in node.rate(200.0):
                    await pub.publish(String(data="x"))
            elif role == "listener":
                sub = node.create_subscription(String, "/f/chatter", qos=KEEP_ALL)
                print("ready", flush=True)
                async for _ in sub:
                    pass
            else:
                node.create_service(AddTwoInts, "/f/slow", slow)
                node.create_action_server(Fibonacci, "/f/fib", fib)
                print("ready", flush=True)
                await anyio.sleep_forever()


async def _grows(counter: Callable[[], int], by: int = 5, timeout: float = WAIT) -> bool:
    start = counter()
    with anyio.move_on_after(timeout):
        while counter() < start + by:
            await anyio.sleep(0.02)
        return True
    return False


async def fault_publisher(endpoint: str) -> FaultOutcome:
    """Kill the publisher: the subscription sees it leave, a new publisher reaches it."""
    from interfaces.std_msgs.msg import String

    talker = start_peer("talker", endpoint)
    try:
        async with Context(**zenoh_options(endpoint)) as ctx, Node("f_sub", context=ctx) as node:
            sub = node.create_subscription(String, "/f/chatter", qos=KEEP_ALL)
            async with anyio.create_task_group() as tg:
                tg.start_soon(_drain, sub)
                flowing = await _grows(lambda: sub.statistics().received)
                talker.send_signal(signal.SIGKILL)
                with anyio.move_on_after(WAIT):
                    while sub.publisher_count:
                        await anyio.sleep(0.02)
                gone = sub.publisher_count == 0
                stop_process(talker)
                talker = start_peer("talker", endpoint)
                resumed = await _grows(lambda: sub.statistics().received)
                tg.cancel_scope.cancel()
        ok = flowing and gone and resumed
        return FaultOutcome(
            "kill publisher", ok, f"left the graph {gone}, new one reached {resumed}"
        )
    finally:
        stop_process(talker)


async def _drain(sub: Any) -> None:
    async for _ in sub:
        pass


async def fault_subscriber(endpoint: str) -> FaultOutcome:
    """Kill a KEEP_ALL subscriber: the publisher neither blocks nor fails; another keeps getting."""
    from interfaces.std_msgs.msg import String

    listener = start_peer("listener", endpoint)
    try:
        async with Context(**zenoh_options(endpoint)) as ctx, Node("f_pub", context=ctx) as node:
            pub = node.create_publisher(String, "/f/chatter", qos=KEEP_ALL)
            mine = node.create_subscription(String, "/f/chatter", qos=KEEP_ALL)
            await pub.wait_for_subscribers(2, timeout=WAIT)
            sent = 0

            async def publish() -> None:
                nonlocal sent
                while True:
                    await pub.publish(String(data="x"))
                    sent += 1
                    await anyio.sleep(0.002)

            async with anyio.create_task_group() as tg:
                tg.start_soon(publish)
                tg.start_soon(_drain, mine)
                await anyio.sleep(0.3)
                listener.send_signal(signal.SIGKILL)
                with anyio.move_on_after(WAIT):
                    while pub.subscription_count > 1:
                        await anyio.sleep(0.02)
                left = pub.subscription_count == 1
                still = await _grows(lambda: sent, by=50) and await _grows(
                    lambda: mine.statistics().received, by=50
                )
                tg.cancel_scope.cancel()
        return FaultOutcome("kill subscriber", left and still, f"left {left}, traffic {still}")
    finally:
        stop_process(listener)


async def fault_server(endpoint: str) -> FaultOutcome:
    """Kill the server mid-request and mid-goal: both end promptly with a typed error."""
    from interfaces.action_tutorials_interfaces.action import Fibonacci
    from interfaces.example_interfaces.srv import AddTwoInts

    server = start_peer("server", endpoint)
    ended: dict[str, str] = {}
    try:
        async with Context(**zenoh_options(endpoint)) as ctx, Node("f_cli", context=ctx) as node:
            client = node.create_client(AddTwoInts, "/f/slow")
            action = node.create_action_client(Fibonacci, "/f/fib")
            await client.wait_for_service(timeout=WAIT)
            await action.wait_for_server(timeout=WAIT)
            goal = await action.send_goal(Fibonacci.Goal(order=3), timeout=WAIT)

            async def outcome(name: str, waiter: Callable[[], Awaitable[Any]]) -> None:
                try:
                    await waiter()
                    ended[name] = "no error"
                except AioroboError as exc:
                    ended[name] = type(exc).__name__
                ended[name + "_at"] = f"{time.monotonic():.3f}"

            async with anyio.create_task_group() as tg:
                tg.start_soon(
                    outcome, "call", lambda: client.call(AddTwoInts.Request(), timeout=30)
                )
                tg.start_soon(outcome, "goal", goal.result)
                await anyio.sleep(0.3)
                killed = time.monotonic()
                server.send_signal(signal.SIGKILL)
                with anyio.move_on_after(WAIT):
                    while len(ended) < 4:
                        await anyio.sleep(0.02)
                tg.cancel_scope.cancel()
        prompt = all(float(ended.get(f"{k}_at", "inf")) - killed < WAIT for k in ("call", "goal"))
        typed = ended.get("call") == ended.get("goal") == ServiceUnavailable.__name__
        return FaultOutcome(
            "kill server mid-request and action server mid-goal",
            prompt and typed and goal.done and goal.status.name == "UNKNOWN",
            f"call: {ended.get('call')}, goal: {ended.get('goal')} (status {goal.status.name})",
        )
    finally:
        stop_process(server)


async def fault_router(endpoint: str) -> FaultOutcome:
    """Kill the router during traffic: peers keep talking directly; a newcomer finds them once
    the router is back."""
    from interfaces.std_msgs.msg import String

    port = int(endpoint.rsplit(":", 1)[1])
    router = start_router(port)
    talker = start_peer("talker", endpoint)
    try:
        async with Context(**zenoh_options(endpoint)) as ctx, Node("f_r", context=ctx) as node:
            sub = node.create_subscription(String, "/f/chatter", qos=KEEP_ALL)
            async with anyio.create_task_group() as tg:
                tg.start_soon(_drain, sub)
                flowing = await _grows(lambda: sub.statistics().received)
                router.send_signal(signal.SIGKILL)
                router.wait()
                direct = await _grows(lambda: sub.statistics().received, by=50)
                router = start_router(port)
                async with (
                    Context(**zenoh_options(endpoint)) as late_ctx,
                    Node("f_late", context=late_ctx) as late,
                ):
                    late_sub = late.create_subscription(String, "/f/chatter", qos=KEEP_ALL)
                    tg.start_soon(_drain, late_sub)
                    rejoined = await _grows(
                        lambda: late_sub.statistics().received, by=5, timeout=10
                    )
                tg.cancel_scope.cancel()
        ok = flowing and direct and rejoined
        return FaultOutcome("kill router", ok, f"peers kept talking {direct}, rejoined {rejoined}")
    finally:
        stop_process(talker)
        stop_process(router)


FAULTS: dict[str, Callable[[str], Awaitable[FaultOutcome]]] = {
    "publisher": fault_publisher,
    "subscriber": fault_subscriber,
    "server": fault_server,
}


async def run_faults() -> list[FaultOutcome]:
    """Every scenario, each against a fresh loopback router."""
    outcomes = []
    for scenario in FAULTS.values():
        port = free_port()
        router = start_router(port)
        try:
            outcomes.append(await scenario(f"tcp/127.0.0.1:{port}"))
        finally:
            stop_process(router)
    outcomes.append(await fault_router(f"tcp/127.0.0.1:{free_port()}"))
    return outcomes
