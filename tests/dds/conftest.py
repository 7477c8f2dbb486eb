"""DDS tests: skipped without the binding; every participant loopback-only (checked), inside a
private network namespace holding only ``lo`` where the machine allows it."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.dds.dds_helpers import guard_participants, isolate_network

# at collection, before any test opens a socket (see dds_helpers.isolate_network)
isolate_network()


@pytest.fixture
def anyio_backend() -> str:
    """The interop tests here run on asyncio (websockets needs it); the conformance suite runs
    the DDS transport on both loops."""
    return "asyncio"


@pytest.fixture(autouse=True)
def loopback_only(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[str]]:
    """Fail any participant that is not loopback-only; isolate the network first."""
    pytest.importorskip("cyclonedds", reason="the DDS binding (aiorobo[dds]) is not installed")
    yield guard_participants(monkeypatch)
