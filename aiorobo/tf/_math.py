"""Rigid transforms as plain 7-tuples ``(tx, ty, tz, qx, qy, qz, qw)``: the lookup hot path.

Tuples of floats are the fastest representation in CPython for a handful of transforms:
composing two costs under a microsecond, where a small numpy call costs about that much
each. Numpy appears only where a batch of points is transformed in one call.

Conventions (tf2's): ``compose(a, b)`` applies ``b`` first, then ``a`` (``a * b``);
quaternions are ``(x, y, z, w)``; interpolation is linear in translation and SLERP (shortest
path) in rotation, as tf2's ``TimeCache::interpolate``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "IDENTITY",
    "Pose7",
    "compose",
    "euler_from_quaternion",
    "interpolate",
    "inverse",
    "quaternion_from_euler",
    "rotate",
    "rotation_matrix",
    "slerp",
    "transform_points",
]

#: ``(tx, ty, tz, qx, qy, qz, qw)``
Pose7 = tuple[float, float, float, float, float, float, float]

IDENTITY: Pose7 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def compose(a: Pose7, b: Pose7) -> Pose7:
    """``a * b``: the transform that applies ``b``, then ``a``."""
    ax, ay, az, qx, qy, qz, qw = a
    bx, by, bz, rx, ry, rz, rw = b
    # v' = v + 2w(q x v) + 2 q x (q x v), with t = 2 (q x v)
    tx = 2.0 * (qy * bz - qz * by)
    ty = 2.0 * (qz * bx - qx * bz)
    tz = 2.0 * (qx * by - qy * bx)
    return (
        bx + qw * tx + (qy * tz - qz * ty) + ax,
        by + qw * ty + (qz * tx - qx * tz) + ay,
        bz + qw * tz + (qx * ty - qy * tx) + az,
        qw * rx + qx * rw + qy * rz - qz * ry,
        qw * ry - qx * rz + qy * rw + qz * rx,
        qw * rz + qx * ry - qy * rx + qz * rw,
        qw * rw - qx * rx - qy * ry - qz * rz,
    )


def inverse(a: Pose7) -> Pose7:
    """The inverse transform (the rotation's conjugate; the translation rotated back)."""
    x, y, z, qx, qy, qz, qw = a
    qx, qy, qz = -qx, -qy, -qz
    tx = 2.0 * (qy * z - qz * y)
    ty = 2.0 * (qz * x - qx * z)
    tz = 2.0 * (qx * y - qy * x)
    return (
        -(x + qw * tx + (qy * tz - qz * ty)),
        -(y + qw * ty + (qz * tx - qx * tz)),
        -(z + qw * tz + (qx * ty - qy * tx)),
        qx,
        qy,
        qz,
        qw,
    )


def rotate(
    q: tuple[float, float, float, float], v: tuple[float, float, float]
) -> tuple[float, float, float]:
    """The vector ``v`` rotated by the unit quaternion ``q``."""
    x, y, z, w = q
    vx, vy, vz = v
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def slerp(
    q0: tuple[float, float, float, float], q1: tuple[float, float, float, float], r: float
) -> tuple[float, float, float, float]:
    """Spherical linear interpolation from ``q0`` (r = 0) to ``q1`` (r = 1), shortest path."""
    x0, y0, z0, w0 = q0
    x1, y1, z1, w1 = q1
    d = x0 * x1 + y0 * y1 + z0 * z1 + w0 * w1
    if d < 0.0:
        d = -d
        x1, y1, z1, w1 = -x1, -y1, -z1, -w1
    if d >= 1.0:
        return q0
    theta = math.acos(d)
    s = math.sin(theta)
    a = math.sin((1.0 - r) * theta) / s
    b = math.sin(r * theta) / s
    return (a * x0 + b * x1, a * y0 + b * y1, a * z0 + b * z1, a * w0 + b * w1)


def interpolate(a: Pose7, b: Pose7, r: float) -> Pose7:
    """tf2's interpolation at ratio ``r``: linear translation, SLERP rotation."""
    ax, ay, az, x0, y0, z0, w0 = a
    bx, by, bz, x1, y1, z1, w1 = b
    d = x0 * x1 + y0 * y1 + z0 * z1 + w0 * w1
    if d < 0.0:
        d = -d
        x1, y1, z1, w1 = -x1, -y1, -z1, -w1
    if d >= 1.0:
        p, q = 1.0, 0.0
    else:
        theta = math.acos(d)
        s = math.sin(theta)
        p = math.sin((1.0 - r) * theta) / s
        q = math.sin(r * theta) / s
    return (
        ax + (bx - ax) * r,
        ay + (by - ay) * r,
        az + (bz - az) * r,
        p * x0 + q * x1,
        p * y0 + q * y1,
        p * z0 + q * z1,
        p * w0 + q * w1,
    )


def quaternion_from_euler(
    roll: float, pitch: float, yaw: float
) -> tuple[float, float, float, float]:
    """``(x, y, z, w)`` of the fixed-axis rotation roll (x), pitch (y), yaw (z), as tf2's
    ``Quaternion::setRPY``."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def euler_from_quaternion(q: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """``(roll, pitch, yaw)`` of a unit quaternion (the inverse of
    :func:`quaternion_from_euler`)."""
    x, y, z, w = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def rotation_matrix(q: tuple[float, float, float, float]) -> np.ndarray[Any, Any]:
    """The 3x3 rotation matrix of a unit quaternion."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def transform_points(pose: Pose7, points: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    """``(N, 3)`` points mapped by ``pose``: a new float64 array.

    Column arithmetic (nine multiply-adds over whole columns), not ``points @ R.T``: for an
    inner dimension of 3, BLAS's matrix product is slower and its threads fight for the cores.
    """
    array = np.asarray(points, dtype=np.float64)
    r = rotation_matrix(pose[3:])  # type: ignore[arg-type]
    x, y, z = array[:, 0], array[:, 1], array[:, 2]
    out = np.empty_like(array)
    for i in range(3):
        column = out[:, i]
        np.multiply(x, r[i, 0], out=column)
        column += r[i, 1] * y
        column += r[i, 2] * z
        column += pose[i]
    return out
