"""Short soaks (seconds) of the mixed workload: memory in one process, Zenoh in three.

The long version: ``aiorobo reliability soak --duration 60``.
"""

from __future__ import annotations

from typing import Any

import anyio
import pytest

from aiorobo.tools.reliability.soak import (
    FINISH_WITHIN,
    QOS_CLASSES,
    RSS_GROWTH_LIMIT,
    ZENOH_RSS_GROWTH_LIMIT,
    ClassCounts,
    SoakPlan,
    SoakResult,
    run_part,
    run_soak,
)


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


@pytest.mark.parametrize("backend", ["asyncio", "trio"])
def test_a_keep_all_publisher_behind_the_plan_is_stopped_and_reported_not_left_waiting(
    backend: str,
) -> None:
    """A RELIABLE KEEP_ALL publisher that owes more than its reader takes (here 1e8 msg/s,
    more than any machine publishes) must not wait for room once the readers stop: the
    readers keep reading until the senders finish, and senders that never finish are stopped
    ``finish_within`` s after the traffic's end, with the part saying so."""
    plan = SoakPlan(nodes=2, topics=1, services=0, actions=0, min_hz=1e8, max_hz=1e8)
    (topic,) = plan.topic_plans()
    assert topic.qos_class == "reliable_keep_all"

    async def run() -> dict[str, Any]:
        with anyio.fail_after(60):  # the bound for what this test is about: a hang
            return await run_part(
                plan, {"transport": "memory"}, duration=0.2, drain=0.2, finish_within=0.3
            )

    part = anyio.run(run, backend=backend)
    assert part["cut_short"] is True
    sent, got = part["sent"][topic.name], part["received"][topic.name]
    # every message counted as sent reached the subscription; the publish cut off was not
    # sent, or (cut at its fairness checkpoint, after the offer) went out uncounted
    assert got["stats_received"] - sent in (0, 1) and got["stats_dropped"] == 0
    assert 0 < got["received"] <= got["stats_received"]
    assert got["gaps"] == 0 and got["reordered"] == 0


def test_a_soak_cut_short_is_a_problem() -> None:
    counts = {name: ClassCounts() for name in QOS_CLASSES}
    result = SoakResult(
        transport="memory",
        processes=1,
        duration=1.0,
        offered_rate=1.0,
        capacity=2.0,
        keep_all_capacity=2.0,
        classes=counts,
        calls={"ok": 1, "wrong": 0, "failed": 0},
        goals={"succeeded": 1, "failed": 0},
        rss_growth=[0],
        peak_rss=0,
        tasks=[(1, 1)],
    )
    assert result.problems() == []
    result.cut_short = 1
    assert result.problems() == [
        f"senders of 1 process(es) had not finished {FINISH_WITHIN:g} s after the end of the "
        "traffic and were stopped"
    ]
