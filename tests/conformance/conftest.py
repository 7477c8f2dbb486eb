"""The transport conformance suite runs every test on each transport (memory and zenoh).

``pair()`` opens two contexts: on memory the same one twice (one process, one transport), on
zenoh two sessions of a loopback router, so that every message crosses the network.
"""

from __future__ import annotations

import sys
from collections.abc import AsyncIterator, Callable, Iterator
from contextlib import AbstractAsyncContextManager, asynccontextmanager
from pathlib import Path

import pytest

from aiorobo import Context

sys.path.insert(0, str(Path(__file__).parent.parent / "zenoh"))
sys.path.insert(0, str(Path(__file__).parent.parent / "dds"))
from dds_helpers import dds_options, guard_participants, isolate_network
from zenoh_helpers import router_process, zenoh_options

# before any test opens a socket: the processes and sessions of every test then share one
# private network namespace (holding only lo) where the machine allows it
isolate_network()

Pair = Callable[[], AbstractAsyncContextManager[tuple[Context, Context]]]


@pytest.fixture(scope="session")
def zenoh_router() -> Iterator[str]:
    """One loopback router for the whole conformance run."""
    with router_process() as endpoint:
        yield endpoint


@pytest.fixture(params=["memory", "zenoh", "dds"])
def transport_name(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """The transport under test (dds: loopback only, in a private network namespace where
    the machine allows it)."""
    if request.param == "dds":
        pytest.importorskip("cyclonedds", reason="the DDS binding is not installed")
        guard_participants(monkeypatch)
    return str(request.param)


@pytest.fixture
def pair(transport_name: str, request: pytest.FixtureRequest) -> Pair:
    """A factory of two contexts that reach each other on the transport under test."""

    @asynccontextmanager
    async def open_pair() -> AsyncIterator[tuple[Context, Context]]:
        if transport_name == "memory":
            async with Context("memory") as ctx:
                yield ctx, ctx
            return
        if transport_name == "dds":
            async with Context("dds", **dds_options()) as a, Context("dds", **dds_options()) as b:
                yield a, b
            return
        options = zenoh_options(request.getfixturevalue("zenoh_router"))
        async with Context("zenoh", **options) as a, Context("zenoh", **options) as b:
            yield a, b

    return open_pair
