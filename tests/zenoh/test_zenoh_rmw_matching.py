"""rmw_zenoh's matching rule across processes: a BEST_EFFORT publisher written in rmw_zenoh's
format by a raw zenoh-python process (``rmw_peer.py --best-effort``, as a sensor driver with
SensorDataQoS appears) reaches a default (RELIABLE) aiorobo subscription, with no
incompatible-QoS event, and the graph still shows the publisher's own QoS."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import anyio
import pytest

from aiorobo import Context, Node, Reliability, interface_from_definition
from tests.zenoh.rmw_peer import SOURCE, TYPE
from tests.zenoh.zenoh_helpers import zenoh_options

pytestmark = pytest.mark.anyio
HERE = Path(__file__).parent
DOMAIN = 0
WAIT = 30.0


@pytest.fixture
def best_effort_peer(router: str) -> Iterator[None]:
    args = [sys.executable, str(HERE / "rmw_peer.py"), router, str(DOMAIN), "--best-effort"]
    proc = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        yield
    finally:
        proc.communicate(timeout=10)  # stdin EOF: the peer stops


async def test_best_effort_rmw_zenoh_process_reaches_a_default_subscription(
    router: str, best_effort_peer: None
) -> None:
    reading = interface_from_definition(TYPE, SOURCE)
    context = Context("zenoh", domain_id=DOMAIN, **zenoh_options(router))
    async with context as ctx, Node("listener", context=ctx) as node:
        sub = node.create_subscription(reading, "/readings")  # the default: RELIABLE
        assert sub.qos.reliability is Reliability.RELIABLE
        assert await sub.wait_for_publishers(1, timeout=WAIT)
        (publisher,) = node.graph.publishers("/readings")
        assert publisher.qos.reliability is Reliability.BEST_EFFORT
        assert publisher.node_name == "raw_node"
        with anyio.fail_after(WAIT):  # the peer publishes at 20 Hz until it is stopped
            first = await sub.receive()
            second = await sub.receive()
        assert first.label.startswith("reading ") and second.value > first.value
        assert not sub.incompatible
