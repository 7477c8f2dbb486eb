"""Short soaks (seconds) of the mixed workload: memory in one process, Zenoh in three.

The long version: ``aiorobo reliability soak --duration 60``.
"""

from __future__ import annotations

import pytest

from aiorobo.tools.reliability.soak import RSS_GROWTH_LIMIT, ZENOH_RSS_GROWTH_LIMIT, run_soak


@pytest.mark.parametrize(
    ("transport", "backend"), [("memory", "asyncio"), ("memory", "trio"), ("zenoh", "asyncio")]
)
def test_short_soak_loses_nothing_and_leaks_nothing(transport: str, backend: str) -> None:
    result = run_soak(transport, duration=3.0, backend=backend)
    assert result.problems() == []
    assert result.processes == (1 if transport == "memory" else 3)
    keep_all = result.classes["reliable_keep_all"]
    assert keep_all.sent > 1000 and keep_all.received == keep_all.sent
    for counts in result.classes.values():
        assert counts.sent == counts.received + counts.dropped
        # the subscriptions count every drop they see; the sequence numbers show all of them
        # (on Zenoh also losses on the network, which no subscription can count)
        assert counts.counted_dropped <= counts.dropped
        if transport == "memory":
            assert counts.counted_dropped == counts.dropped
        assert counts.reordered == 0
    assert result.offered_rate <= result.capacity / 2
    assert result.calls["ok"] > 50 and result.goals["succeeded"] > 10
    limit = ZENOH_RSS_GROWTH_LIMIT if transport == "zenoh" else RSS_GROWTH_LIMIT
    assert result.rss_limit == limit
    assert all(growth < limit for growth in result.rss_growth)
    assert all(after <= before for before, after in result.tasks)
