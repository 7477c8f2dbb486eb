"""An independent reference for the tf tests: the same chain composed with numpy 4x4 matrices
and scipy's SLERP (nothing from aiorobo.tf's math)."""

from __future__ import annotations

import bisect
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

#: frame -> (parent, stamps (ns, sorted), poses (tx, ty, tz, qx, qy, qz, qw) per stamp), or
#: (parent, None, pose) for a static frame
Tree = dict[str, tuple[str, Any, Any]]


def matrix(pose: Any) -> np.ndarray[Any, Any]:
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(pose[3:]).as_matrix()
    m[:3, 3] = pose[:3]
    return m


def link_matrix(tree: Tree, frame: str, time: int) -> np.ndarray[Any, Any]:
    """The child-in-parent matrix of ``frame`` at ``time`` (scipy SLERP between samples)."""
    _, stamps, poses = tree[frame]
    if stamps is None:
        return matrix(poses)
    i = bisect.bisect_left(stamps, time)
    if stamps[i] == time:
        return matrix(poses[i])
    t0, t1 = stamps[i - 1], stamps[i]
    a, b = np.asarray(poses[i - 1]), np.asarray(poses[i])
    r = (time - t0) / (t1 - t0)
    slerp = Slerp([0.0, 1.0], Rotation.from_quat([a[3:], b[3:]]))
    m = np.eye(4)
    m[:3, :3] = slerp([r]).as_matrix()[0]
    m[:3, 3] = a[:3] + (b[:3] - a[:3]) * r
    return m


def path_to_root(tree: Tree, frame: str) -> list[str]:
    path = [frame]
    while path[-1] in tree:
        path.append(tree[path[-1]][0])
    return path


def expected(tree: Tree, target: str, source: str, time: int) -> np.ndarray[Any, Any]:
    """The 4x4 matrix mapping source coordinates to target coordinates at ``time``."""
    up_source = path_to_root(tree, source)
    up_target = path_to_root(tree, target)
    common = next(f for f in up_source if f in up_target)
    source_to_common = np.eye(4)
    for frame in up_source[: up_source.index(common)]:
        source_to_common = link_matrix(tree, frame, time) @ source_to_common
    target_to_common = np.eye(4)
    for frame in up_target[: up_target.index(common)]:
        target_to_common = link_matrix(tree, frame, time) @ target_to_common
    return np.asarray(np.linalg.inv(target_to_common) @ source_to_common)


def errors(pose: Any, reference: np.ndarray[Any, Any]) -> tuple[float, float]:
    """(translation error, rotation angle error in radians) of ``pose`` against a matrix."""
    got = matrix(pose)
    translation = float(np.linalg.norm(got[:3, 3] - reference[:3, 3]))
    delta = Rotation.from_matrix(got[:3, :3].T @ reference[:3, :3])
    return translation, float(delta.magnitude())
