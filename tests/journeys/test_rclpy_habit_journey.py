"""An rclpy user's node class, run the way they run it: ``aiorobo run file.py:Talker`` with
ROS arguments. It creates a publisher and a timer in ``__init__`` (the chapter's pattern) and
a listener in another process-less node of the same file hears it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

TALKER = """
import aiorobo
from aiorobo import Node
from interfaces.std_msgs.msg import String


class Talker(Node):
    def __init__(self):
        super().__init__("talker")
        self.publisher = self.create_publisher(String, "chatter", 10)
        self.timer = self.create_timer(0.05, self.timer_callback)
        self.count = 0

    async def timer_callback(self):
        await self.publisher.publish(String(data=f"Hello World: {self.count}"))
        self.count += 1


class Listener(Node):
    def __init__(self):
        super().__init__("listener")

    @aiorobo.subscription(String, "chatter")
    async def listen(self, messages):
        async for msg in messages:
            self.logger.info("I heard: %s", msg.data)


def both():
    return [Talker(), Listener()]
"""


def test_node_class_runs_with_aiorobo_run(tmp_path: Path, user_env: dict[str, str]) -> None:
    (tmp_path / "talker.py").write_text(TALKER)
    done = subprocess.run(
        [sys.executable, "-m", "aiorobo.cli", "run", "talker.py:both", "--duration", "3",
         "--ros-args", "-r", "chatter:=talk"],
        cwd=tmp_path,
        env=user_env,
        capture_output=True,
        text=True,
        timeout=60,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    heard = [line for line in done.stderr.splitlines() if "I heard: Hello World:" in line]
    assert heard, done.stderr
    assert "[listener]" in heard[0]
