"""kill -9 of each kind of process during traffic, and handlers that raise, hang or ignore
cancellation (on both backends)."""

from __future__ import annotations

import logging
import signal
import subprocess
import sys
import textwrap

import anyio
import pytest

from aiorobo import Node
from aiorobo.testing import wait_until
from aiorobo.testing.processes import free_port, stop_process
from aiorobo.testing.zenoh_router import start_router
from aiorobo.tools.reliability.faults import FAULTS, fault_router


@pytest.mark.parametrize("kind", list(FAULTS))
def test_kill_9_during_traffic_the_survivors_keep_working(kind: str) -> None:
    port = free_port()
    router = start_router(port)
    try:
        outcome = anyio.run(FAULTS[kind], f"tcp/127.0.0.1:{port}")
    finally:
        stop_process(router)
    assert outcome.survived, outcome.detail


def test_kill_9_of_the_router_peers_keep_talking_and_rejoin() -> None:
    outcome = anyio.run(fault_router, f"tcp/127.0.0.1:{free_port()}")
    assert outcome.survived, outcome.detail


@pytest.mark.anyio
async def test_raising_hanging_and_stubborn_handlers_are_named_and_others_run(
    anyio_backend: str, caplog: pytest.LogCaptureFixture
) -> None:
    node = Node("mixed", grace_period=0.2)
    beats = 0
    stubborn_done = anyio.Event()

    @node.task()
    async def raises() -> None:
        raise RuntimeError("boom")

    @node.task()
    async def hangs() -> None:
        await anyio.sleep_forever()  # cancellable: stops at shutdown

    @node.task()
    async def ignores_cancellation() -> None:
        try:
            await anyio.sleep_forever()
        finally:
            with anyio.CancelScope(shield=True):
                await anyio.sleep(0.5)  # past the grace period, then it gives up
            stubborn_done.set()

    @node.task()
    async def healthy() -> None:
        nonlocal beats
        while True:
            beats += 1
            await anyio.sleep(0.005)

    with caplog.at_level(logging.ERROR):
        async with node:
            await wait_until(
                lambda: beats > 5 and any("raises" in r.getMessage() for r in caplog.records)
            )
    assert stubborn_done.is_set()
    assert beats > 5  # the failing handler did not stop the healthy one
    messages = [r.getMessage() for r in caplog.records]
    assert any("raises" in m and "/mixed" in m for m in messages)
    stuck = [m for m in messages if "did not stop within the 0.2 s grace period" in m]
    assert len(stuck) == 1 and "ignores_cancellation" in stuck[0] and "hangs" not in stuck[0]


def test_run_on_trio_exits_3_within_the_grace_period_naming_the_handler() -> None:
    script = textwrap.dedent(
        """
        import trio, aiorobo
        from aiorobo import Node
        node = Node("stubborn", grace_period=0.5)

        @node.task()
        async def ignores_cancellation():
            print("ready", flush=True)
            while True:
                try:
                    await trio.sleep(10)
                except trio.Cancelled:
                    pass

        aiorobo.run(node, backend="trio")
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 3, err  # it gave up on the handler (communicate bounds the wait)
    assert "ignores_cancellation" in err and "did not stop within the 0.5 s grace period" in err
