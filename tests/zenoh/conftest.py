"""Fixtures for the Zenoh tests: one loopback router per test module."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from aiorobo.testing.zenoh_router import router_process


@pytest.fixture(scope="module")
def router() -> Iterator[str]:
    """The endpoint of a loopback router (``tcp/127.0.0.1:PORT``)."""
    with router_process() as endpoint:
        yield endpoint
