"""Every check of the transport conformance suite, on every transport (see conftest.py), the
way a third-party transport runs it (see :mod:`aiorobo.testing.transport_conformance`)."""

from __future__ import annotations

import contextlib
from collections.abc import AsyncIterator

import pytest

from aiorobo import Context
from aiorobo.testing import transport_conformance
from aiorobo.testing.transport_conformance import (
    CHECKS,
    Check,
    ContextPair,
    check_transport,
    memory_pair,
)

pytestmark = pytest.mark.anyio


@pytest.mark.parametrize("check", CHECKS, ids=lambda check: check.__name__)
async def test_transport_conforms(check: Check, pair: ContextPair) -> None:
    await check(pair)


async def test_the_suite_fails_a_transport_that_delivers_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # two separate memory contexts do not reach each other: the first check must fail
    monkeypatch.setattr(transport_conformance, "WAIT", 0.5)

    @contextlib.asynccontextmanager
    async def unconnected() -> AsyncIterator[tuple[Context, Context]]:
        async with Context("memory") as a, Context("memory") as b:
            yield a, b

    with pytest.raises(AssertionError):
        await CHECKS[0](unconnected)


@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_check_transport_runs_every_check(anyio_backend: str) -> None:
    await check_transport(memory_pair)
