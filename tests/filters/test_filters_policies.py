"""message_filters policies with hand-made stamps (ns), checked against ROS's algorithms."""

from __future__ import annotations

import itertools
import random

import pytest

from aiorobo.filters import ApproximateTimePolicy, ExactTimePolicy


def stamp(msg: tuple[str, int]) -> int:
    return msg[1]


def feed(policy: ExactTimePolicy | ApproximateTimePolicy, arrivals: list[tuple[str, int]]):
    """Add ``(topic letter, stamp)`` arrivals; return what each arrival let out."""
    out = []
    for msg in arrivals:
        out.append(policy.add("abc".index(msg[0]), msg))
    return out


# -- ExactTime -------------------------------------------------------------------------------


def test_exact_matches_equal_stamps_in_subscription_order() -> None:
    policy = ExactTimePolicy(2, stamp=stamp)
    assert feed(policy, [("b", 5), ("a", 5)]) == [[], [(("a", 5), ("b", 5))]]


def test_exact_drops_older_incomplete_tuples_after_a_match() -> None:
    policy = ExactTimePolicy(2, stamp=stamp)
    out = feed(policy, [("a", 1), ("a", 2), ("b", 2), ("b", 1)])
    assert out[2] == [(("a", 2), ("b", 2))]
    assert policy.dropped == 1  # the tuple at 1 could not complete any more and was dropped
    assert out[3] == []  # a late b@1 starts a new tuple, as in ROS (no check on old stamps)


def test_exact_queue_size_drops_the_oldest_tuples() -> None:
    policy = ExactTimePolicy(2, queue_size=2, stamp=stamp)
    out = feed(policy, [("a", 1), ("a", 2), ("a", 3), ("b", 1), ("b", 2)])
    assert policy.dropped == 2  # a@1 at the third tuple, then b@1's new tuple at once
    assert out[3] == [] and out[4] == [(("a", 2), ("b", 2))]


def test_exact_same_stamp_twice_keeps_the_latest() -> None:
    policy = ExactTimePolicy(2, stamp=stamp)
    first, second = ("a", 7), ("a", 7)
    policy.add(0, first)
    policy.add(0, second)
    (pair,) = policy.add(1, ("b", 7))
    assert pair[0] is second


def test_exact_out_of_order_arrivals_across_topics() -> None:
    policy = ExactTimePolicy(3, stamp=stamp)
    out = feed(policy, [("c", 2), ("a", 1), ("b", 2), ("c", 1), ("a", 2), ("b", 1)])
    assert out[4] == [(("a", 2), ("b", 2), ("c", 2))]
    assert policy.dropped == 1  # the tuple at 1 is older than the match at 2
    assert out[5] == []


# -- ApproximateTime -------------------------------------------------------------------------


def test_approximate_emits_a_set_once_the_pivot_is_exhausted() -> None:
    policy = ApproximateTimePolicy(2, stamp=stamp)
    out = feed(policy, [("a", 0), ("b", 1), ("a", 10), ("b", 11), ("a", 20)])
    # (a0, b1) cannot be proved best until the next a arrives, as in ROS
    assert out == [[], [], [(("a", 0), ("b", 1))], [], [(("a", 10), ("b", 11))]]


def test_approximate_perfect_sync_comes_out_at_once() -> None:
    policy = ApproximateTimePolicy(3, stamp=stamp)
    out = feed(policy, [("a", 5), ("b", 5), ("c", 5)])
    assert out[2] == [(("a", 5), ("b", 5), ("c", 5))]


def test_approximate_replaces_the_candidate_with_a_tighter_set() -> None:
    policy = ApproximateTimePolicy(2, stamp=stamp)
    out = feed(policy, [("a", 0), ("b", 5), ("a", 9)])
    assert out[2] == [(("a", 9), ("b", 5))]  # spread 4 beats (a0, b5)'s 5; a0 is discarded
    assert policy.add(0, ("a", 20)) == []


def test_approximate_max_interval_rejects_wide_sets() -> None:
    policy = ApproximateTimePolicy(2, max_interval=5, stamp=stamp)
    out = feed(policy, [("a", 0), ("b", 10), ("a", 10)])
    assert out == [[], [], [(("a", 10), ("b", 10))]]  # (a0, b10) spreads 10 > 5: a0 dropped


def test_approximate_queue_overflow_drops_the_oldest_of_that_topic() -> None:
    policy = ApproximateTimePolicy(2, queue_size=2, stamp=stamp)
    out = feed(policy, [("a", 0), ("a", 1), ("a", 2), ("b", 1)])
    assert policy.dropped == 1
    assert out[3] == [(("a", 1), ("b", 1))]


def test_approximate_lower_bounds_prove_optimality_early() -> None:
    # with a lower bound of 10 between messages of a, no later a can beat (a0, b1)
    policy = ApproximateTimePolicy(2, lower_bounds=[10, 0], stamp=stamp)
    assert feed(policy, [("a", 0), ("b", 1)]) == [[], [(("a", 0), ("b", 1))]]


def test_approximate_three_topics_with_jitter() -> None:
    policy = ApproximateTimePolicy(3, stamp=stamp)
    arrivals = [("a", 0), ("b", 2), ("c", 1), ("a", 10), ("c", 9), ("b", 12), ("a", 20)]
    arrivals.append(("c", 19))
    out = feed(policy, arrivals)
    assert out[3] == [(("a", 0), ("b", 2), ("c", 1))]
    # a@20 joins a non-empty queue, which (as in ROS) does not run the search; c@19 does
    assert out[6] == []
    assert out[7] == [(("a", 10), ("b", 12), ("c", 9))]


@pytest.mark.parametrize("seed", range(20))
def test_approximate_invariants_on_random_streams(seed: int) -> None:
    """Each message is used once, sets come out in time order, spreads stay in bound."""
    rng = random.Random(seed)
    topics, bound = 3, 30
    policy = ApproximateTimePolicy(topics, queue_size=5, max_interval=bound, stamp=stamp)
    sets = []
    for k in range(100):  # every topic publishes once per 50 ns period, with jitter
        burst = [(t, k * 50 + rng.randrange(0, 20)) for t in range(topics)]
        if rng.random() < 0.1:
            burst.pop(rng.randrange(topics))  # a lost message
        rng.shuffle(burst)
        for topic, t in burst:
            sets += policy.add(topic, ("abc"[topic], t))
    assert len(sets) > 60
    used = [m for s in sets for m in s]
    assert len(used) == len(set(used))
    for earlier, later in itertools.pairwise(sets):
        assert all(e[1] < lt[1] for e, lt in zip(earlier, later, strict=True))
    for s in sets:
        assert [m[0] for m in s] == ["a", "b", "c"]
        assert max(m[1] for m in s) - min(m[1] for m in s) <= bound


def test_policy_arguments_are_checked() -> None:
    with pytest.raises(ValueError, match="at least 2"):
        ExactTimePolicy(1)
    with pytest.raises(ValueError, match="queue_size"):
        ApproximateTimePolicy(2, queue_size=0)
    with pytest.raises(ValueError, match="one value per topic"):
        ApproximateTimePolicy(2, lower_bounds=[1])
