"""Lookups against an independent computation (numpy 4x4 matrices and scipy SLERP) on random
trees of up to 30 frames with random time series and query times."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from aiorobo.tf import Buffer, ExtrapolationError
from tests.tf.tf_reference import Tree, errors, expected, path_to_root

pytest.importorskip("scipy")

NS = 1_000_000_000


def random_quaternion(rng: random.Random) -> tuple[float, float, float, float]:
    q = [rng.gauss(0.0, 1.0) for _ in range(4)]
    n = math.sqrt(sum(v * v for v in q))
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def random_pose(rng: random.Random) -> tuple[float, ...]:
    return (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5), *random_quaternion(rng))


def random_tree(rng: random.Random, size: int) -> Tree:
    """Frame i's parent is one of the frames before it; a third of the links are static."""
    tree: Tree = {}
    for i in range(1, size):
        parent = f"f{rng.randrange(i)}"
        if rng.random() < 0.33:
            tree[f"f{i}"] = (parent, None, random_pose(rng))
        else:
            count = rng.randint(2, 12)
            stamps = sorted(rng.sample(range(1 * NS, 9 * NS, 1_000_000), count))
            tree[f"f{i}"] = (parent, stamps, [random_pose(rng) for _ in stamps])
    return tree


def fill(tree: Tree) -> Buffer:
    buffer = Buffer(cache_time=100.0)
    for frame, (parent, stamps, poses) in tree.items():
        if stamps is None:
            assert buffer.set_pose(frame, parent, 0, poses, is_static=True)
        else:
            for stamp, pose in zip(stamps, poses, strict=True):
                assert buffer.set_pose(frame, parent, stamp, pose)
    return buffer


def valid_range(tree: Tree, target: str, source: str) -> tuple[int, int]:
    """The times at which every dynamic link between the frames has data."""
    up_s, up_t = path_to_root(tree, source), path_to_root(tree, target)
    common = next(f for f in up_s if f in up_t)
    links = up_s[: up_s.index(common)] + up_t[: up_t.index(common)]
    lo, hi = 0, 1 << 62
    for frame in links:
        stamps = tree[frame][1]
        if stamps is not None:
            lo, hi = max(lo, stamps[0]), min(hi, stamps[-1])
    return lo, hi


@pytest.mark.parametrize("seed", range(25))
def test_random_trees_match_numpy_and_scipy(seed: int) -> None:
    rng = random.Random(seed)
    tree = random_tree(rng, rng.randint(2, 30))
    buffer = fill(tree)
    names = ["f0", *tree]
    worst = (0.0, 0.0)
    checked = 0
    for _ in range(40):
        target, source = rng.choice(names), rng.choice(names)
        lo, hi = valid_range(tree, target, source)
        if lo > hi:
            continue
        if hi == 1 << 62:  # only static links: any time
            lo, hi = 1, 10 * NS
        time = rng.randint(lo, hi) if rng.random() < 0.9 else rng.choice([lo, hi])
        pose, stamp = buffer.lookup_pose(target, source, time)
        assert stamp == time
        t_err, r_err = errors(pose, expected(tree, target, source, time))
        worst = (max(worst[0], t_err), max(worst[1], r_err))
        checked += 1
    assert checked > 0
    assert worst[0] <= 1e-9 and worst[1] <= 1e-9, worst


@pytest.mark.parametrize("seed", range(10))
def test_latest_common_time_is_the_oldest_newest_stamp_on_the_path(seed: int) -> None:
    rng = random.Random(1000 + seed)
    tree = random_tree(rng, rng.randint(3, 30))
    buffer = fill(tree)
    names = ["f0", *tree]
    for _ in range(30):
        target, source = rng.choice(names), rng.choice(names)
        if target == source:
            continue
        lo, hi = valid_range(tree, target, source)
        latest = 0 if hi == 1 << 62 else hi
        assert buffer.latest_common_time(target, source) == latest
        if lo > hi:  # the newest common time is before some link's oldest data
            with pytest.raises(ExtrapolationError, match="extrapolation into the past"):
                buffer.lookup_pose(target, source)
            continue
        pose, stamp = buffer.lookup_pose(target, source)  # time None: latest common
        assert stamp == latest
        t_err, r_err = errors(pose, expected(tree, target, source, stamp if stamp else 1))
        assert t_err <= 1e-9 and r_err <= 1e-9


def test_a_chain_in_both_directions_is_inverse() -> None:
    rng = random.Random(7)
    tree = random_tree(rng, 12)
    buffer = fill(tree)
    for frame in tree:
        for other in tree:
            lo, hi = valid_range(tree, frame, other)
            if lo > hi or frame == other:
                continue
            time = hi if hi != 1 << 62 else 5 * NS
            forward, _ = buffer.lookup_pose(frame, other, time)
            backward, _ = buffer.lookup_pose(other, frame, time)
            from tests.tf.tf_reference import matrix

            product = matrix(forward) @ matrix(backward)
            assert np.allclose(product, np.eye(4), atol=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_samples_inserted_out_of_order_give_the_same_lookups(seed: int) -> None:
    rng = random.Random(2000 + seed)
    tree = random_tree(rng, 15)
    in_order = fill(tree)
    shuffled = Buffer(cache_time=100.0)
    samples = [
        (frame, parent, stamp, pose)
        for frame, (parent, stamps, poses) in tree.items()
        if stamps is not None
        for stamp, pose in zip(stamps, poses, strict=True)
    ]
    rng.shuffle(samples)
    for frame, (parent, stamps, pose) in tree.items():
        if stamps is None:
            shuffled.set_pose(frame, parent, 0, pose, is_static=True)
    for frame, parent, stamp, pose in samples:
        assert shuffled.set_pose(frame, parent, stamp, pose)
    names = ["f0", *tree]
    for _ in range(40):
        target, source = rng.choice(names), rng.choice(names)
        lo, hi = valid_range(tree, target, source)
        if lo > hi:
            continue
        time = rng.randint(lo, hi) if hi != 1 << 62 else 5 * NS
        assert shuffled.lookup_pose(target, source, time) == in_order.lookup_pose(
            target, source, time
        )
