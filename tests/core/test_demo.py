"""The README's demo runs to its end and shows a topic, a service and an action working."""

from __future__ import annotations

import pytest

from aiorobo.tools.demo import run_demo

pytestmark = pytest.mark.anyio


async def test_demo_prints_messages_service_and_action() -> None:
    lines: list[str] = []
    await run_demo(count=3, rate_hz=100.0, echo=lines.append)
    text = "\n".join(lines)
    assert "heard:      'Hello 2'" in text
    assert "2 + 3 = 5" in text
    assert "result:   [0, 1, 1, 2, 3, 5]" in text
