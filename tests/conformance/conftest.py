"""The transport conformance suite (:mod:`aiorobo.testing.transport_conformance`) runs on each
of aiorobo's transports.

``pair()`` opens two contexts: on memory the same one twice (one process, one transport), on
zenoh two sessions of a loopback router, on dds two loopback-only participants, so that every
message crosses the network.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Iterator
from contextlib import asynccontextmanager

import pytest

from aiorobo import Context
from aiorobo.testing.transport_conformance import ContextPair, memory_pair, zenoh_pair
from aiorobo.testing.zenoh_router import router_process
from tests.dds.dds_helpers import dds_options, guard_participants, isolate_network

# before any test opens a socket: the processes and sessions of every test then share one
# private network namespace (holding only lo) where the machine allows it
isolate_network()


@pytest.fixture(scope="session")
def conformance_router() -> Iterator[str]:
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


@asynccontextmanager
async def dds_pair() -> AsyncIterator[tuple[Context, Context]]:
    """Two loopback-only DDS participants of the session's domain."""
    async with Context("dds", **dds_options()) as a, Context("dds", **dds_options()) as b:
        yield a, b


@pytest.fixture
def pair(transport_name: str, request: pytest.FixtureRequest) -> ContextPair:
    """A factory of two contexts that reach each other on the transport under test."""
    if transport_name == "memory":
        return memory_pair
    if transport_name == "dds":
        return dds_pair
    return zenoh_pair(request.getfixturevalue("conformance_router"))
