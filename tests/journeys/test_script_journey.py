"""A plain script, outside ``aiorobo.run()``: ``async with Node(...)`` with a subscription
handler that raises. The user reads stderr: the failure and the node's own log lines are
there, and the dead subscription no longer counts as a reader."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = """
import anyio
from aiorobo import Node
from interfaces.std_msgs.msg import String

async def main():
    async with Node("script") as node:
        node.logger.warning("a warning from the script")
        failed = anyio.Event()

        @node.subscription(String, "chatter")
        async def listen(messages):
            async for msg in messages:
                failed.set()
                raise ValueError(f"cannot handle {msg.data!r}")

        pub = node.create_publisher(String, "chatter")
        await pub.wait_for_subscribers(1, timeout=10)
        await pub.publish(String(data="boom"))
        await failed.wait()
        with anyio.fail_after(10):
            while pub.subscription_count:
                await anyio.sleep(0.01)
        print("readers left:", pub.subscription_count, flush=True)

anyio.run(main)
"""


def test_handler_error_and_logs_reach_stderr(tmp_path: Path, user_env: dict[str, str]) -> None:
    script = tmp_path / "script.py"
    script.write_text(SCRIPT)
    done = subprocess.run(
        [sys.executable, str(script)], env=user_env, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "readers left: 0"
    assert "[WARNING]" in done.stderr and "a warning from the script" in done.stderr
    assert "handler" in done.stderr and "listen" in done.stderr
    assert "ValueError: cannot handle 'boom'" in done.stderr  # with its traceback
