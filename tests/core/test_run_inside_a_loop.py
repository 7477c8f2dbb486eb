"""``aiorobo.run(node)`` where an event loop already runs (a Jupyter cell, an async function)
says in one line what to use instead, on asyncio and trio."""

from __future__ import annotations

import pytest

import aiorobo
from aiorobo import LoopRunningError, Node

pytestmark = pytest.mark.anyio


async def test_run_inside_a_running_loop_says_what_to_use() -> None:
    with pytest.raises(LoopRunningError) as caught:
        aiorobo.run(Node("nb"))
    message = str(caught.value)
    assert "\n" not in message
    assert "await node.start()" in message and "await aiorobo.run_async(node)" in message
    assert isinstance(caught.value, RuntimeError)  # what asyncio itself would have raised
