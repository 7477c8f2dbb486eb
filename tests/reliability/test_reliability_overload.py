"""A publisher at full speed into a slow reader: KEEP_ALL pushes back, KEEP_LAST drops."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from aiorobo.testing.zenoh_router import router_process, zenoh_options
from aiorobo.tools.reliability.overload import DEPTH, run_overload

pytestmark = pytest.mark.anyio


@pytest.fixture(scope="module")
def router() -> Iterator[str]:
    with router_process() as endpoint:
        yield endpoint


@pytest.fixture(params=["memory", "zenoh"])
def options(request: pytest.FixtureRequest, anyio_backend: str) -> dict[str, Any]:
    if request.param == "memory":
        return {"transport": "memory"}
    if anyio_backend != "asyncio":
        pytest.skip("one backend is enough for Zenoh here")
    return zenoh_options(request.getfixturevalue("router"))


async def test_keep_all_backpressure_reaches_the_publisher(options: dict[str, Any]) -> None:
    result = await run_overload(options, keep_all=True, seconds=0.6)
    assert result.problems() == []
    assert result.received == result.sent and result.dropped == 0
    assert result.max_queued <= DEPTH
    # the publisher went at the reader's pace (plus what the queue absorbed), whatever the
    # machine's load (a ratio against the fast-reader run fails when both runs are slowed)
    assert result.slow_reader_rate <= 1.5 * result.reader_rate + DEPTH / 0.6
    assert result.rss_growth < 1 << 20


async def test_keep_last_publisher_keeps_its_pace(options: dict[str, Any]) -> None:
    result = await run_overload(options, keep_all=False, seconds=0.6)
    assert result.problems() == []
    assert result.sent == result.received + result.dropped
    # the reader took only a small part: the publisher did not wait for it (a ratio of the
    # rates of two runs would fail when load slows one of them)
    assert result.dropped > result.received
    assert result.max_queued <= DEPTH
