"""Waiting lookups, watch() and transform(), on asyncio and trio: a lookup wakes on the data
that completes the chain (one retry per insertion, no polling), ends cleanly when its scope is
cancelled, and times out with TransformTimeout."""

from __future__ import annotations

from typing import Any

import anyio
import numpy as np
import pytest

from aiorobo.tf import (
    Buffer,
    ExtrapolationError,
    InvalidArgument,
    LookupError,
    TransformTimeout,
    quaternion_from_euler,
)
from aiorobo.tf._math import Pose7
from interfaces.builtin_interfaces.msg import Time
from interfaces.geometry_msgs.msg import (
    Point,
    PointStamped,
    Pose,
    PoseStamped,
    PoseWithCovariance,
    PoseWithCovarianceStamped,
    Quaternion,
    Transform,
    TransformStamped,
    Vector3,
    Vector3Stamped,
)
from interfaces.std_msgs.msg import Header

pytestmark = pytest.mark.anyio
NS = 1_000_000_000
UNIT = (0.0, 0.0, 0.0, 1.0)
YAW90 = quaternion_from_euler(0.0, 0.0, np.pi / 2)


class CountingBuffer(Buffer):
    """Counts lookup attempts; ``tried`` is set at each one."""

    def __init__(self) -> None:
        super().__init__()
        self.attempts = 0
        self.tried = anyio.Event()

    def lookup_pose(self, target: str, source: str, time_ns: int = 0) -> tuple[Pose7, int]:
        self.attempts += 1
        self.tried.set()
        return super().lookup_pose(target, source, time_ns)

    async def next_attempt(self) -> None:
        await self.tried.wait()
        self.tried = anyio.Event()


async def test_a_waiting_lookup_retries_once_per_insertion_and_returns_on_the_completing_one() -> (
    None
):
    buffer = CountingBuffer()
    buffer.set_pose("base", "odom", 1 * NS, (1.0, 0, 0, *UNIT))
    result: list[Any] = []
    async with anyio.create_task_group() as tg:

        async def wait() -> None:
            result.append(await buffer.lookup_transform("odom", "laser", Time(sec=1), timeout=30))

        tg.start_soon(wait)
        await buffer.next_attempt()
        assert buffer.attempts == 1 and not result
        buffer.set_pose("other", "odom", 1 * NS, (0.0, 0, 0, *UNIT))  # unrelated: one retry
        await buffer.next_attempt()
        assert buffer.attempts == 2 and not result
        buffer.set_pose("laser", "base", 0, (0.5, 0, 0, *UNIT), is_static=True)  # completes it
    assert buffer.attempts == 3
    (t,) = result
    assert t.transform.translation.x == 1.5 and t.header.stamp == Time(sec=1)


async def test_a_waiting_lookup_is_cancelled_cleanly_by_a_scope() -> None:
    buffer = CountingBuffer()
    buffer.set_pose("base", "odom", 1 * NS, (1.0, 0, 0, *UNIT))
    with anyio.CancelScope() as scope:
        async with anyio.create_task_group() as tg:
            tg.start_soon(buffer.lookup_transform, "odom", "laser", None, 30.0)
            await buffer.next_attempt()
            scope.cancel()
    assert scope.cancelled_caught
    # nothing is left waiting, and the buffer works as before
    buffer.set_pose("laser", "base", 0, (0.5, 0, 0, *UNIT), is_static=True)
    assert buffer.attempts == 1
    t = await buffer.lookup_transform("odom", "laser")
    assert t.transform.translation.x == 1.5


async def test_a_waiting_lookup_times_out_with_the_reason() -> None:
    buffer = Buffer()
    buffer.set_pose("base", "odom", 1 * NS, (1.0, 0, 0, *UNIT))
    with pytest.raises(TransformTimeout) as error:
        await buffer.lookup_transform("odom", "base", 2.0, timeout=0.05)
    assert isinstance(error.value, TimeoutError)
    assert isinstance(error.value.reason, ExtrapolationError)
    assert "Timed out after 0.05 s waiting for the transform from [base] to [odom]" in str(
        error.value
    )
    assert not await buffer.wait_for_transform("odom", "nope", timeout=0.01)
    with pytest.raises(LookupError):  # timeout 0: the lookup's own error, at once
        await buffer.lookup_transform("odom", "nope", timeout=0)
    with pytest.raises(InvalidArgument):  # bad arguments never wait
        await buffer.lookup_transform("odom", "/base", timeout=30)


async def test_a_time_older_than_the_cache_can_never_come_back_and_fails_at_once() -> None:
    buffer = Buffer(cache_time=1.0)
    buffer.set_pose("base", "odom", 5 * NS, (1.0, 0, 0, *UNIT))
    buffer.set_pose("base", "odom", 6 * NS, (1.0, 0, 0, *UNIT))
    with anyio.fail_after(10):  # raises its ExtrapolationError without waiting 30 s
        with pytest.raises(ExtrapolationError, match="into the past"):
            await buffer.lookup_transform("odom", "base", 4.5, timeout=30)


async def test_lookup_transform_full() -> None:
    buffer = Buffer()
    buffer.set_pose("base", "odom", 1 * NS, (1.0, 0, 0, *UNIT))
    buffer.set_pose("base", "odom", 2 * NS, (3.0, 0, 0, *UNIT))
    buffer.set_pose("laser", "base", 0, (0.5, 0, 0, *UNIT), is_static=True)
    t = await buffer.lookup_transform_full("base", 2.0, "laser", 1.0, "odom")
    # laser at 1 s is at odom x=1.5; the base at 2 s is at odom x=3: -1.5 in the base
    assert t.transform.translation.x == pytest.approx(-1.5)
    assert t.header.stamp == Time(sec=2) and t.header.frame_id == "base"


async def test_watch_yields_each_change_and_waits_while_unavailable() -> None:
    buffer = Buffer()
    seen: list[float] = []
    async with anyio.create_task_group() as tg:
        ready = anyio.Event()

        async def follow() -> None:
            async for t in buffer.watch("odom", "base"):
                seen.append(t.transform.translation.x)
                ready.set()
                if len(seen) == 3:
                    return

        tg.start_soon(follow)
        for n in range(3):
            await anyio.lowlevel.checkpoint()
            ready = anyio.Event()
            buffer.set_pose("base", "odom", (n + 1) * NS, (float(n), 0, 0, *UNIT))
            buffer.set_pose("base", "odom", (n + 1) * NS, (9.0, 0, 0, *UNIT))  # repeated: no yield
            await ready.wait()
    assert seen == [0.0, 1.0, 2.0]


def header(frame: str, sec: int = 1) -> Header:
    return Header(stamp=Time(sec=sec), frame_id=frame)


async def test_transform_geometry_messages() -> None:
    buffer = Buffer()
    buffer.set_pose("laser", "odom", 1 * NS, (1.0, 2.0, 0.0, *YAW90))
    point = await buffer.transform(PointStamped(header=header("laser"), point=Point(x=1.0)), "odom")
    assert point.header.frame_id == "odom" and point.header.stamp == Time(sec=1)
    assert (point.point.x, point.point.y, point.point.z) == pytest.approx((1.0, 3.0, 0.0))
    vector = await buffer.transform(
        Vector3Stamped(header=header("laser"), vector=Vector3(x=1.0)), "odom"
    )
    assert (vector.vector.x, vector.vector.y) == pytest.approx((0.0, 1.0))  # no translation
    pose = await buffer.transform(PoseStamped(header=header("laser"), pose=Pose()), "odom")
    assert pose.pose.position.x == pytest.approx(1.0)
    assert pose.pose.orientation.z == pytest.approx(YAW90[2])
    covariance = np.zeros(36)
    covariance[0] = 4.0  # variance along the laser's x
    with_cov = await buffer.transform(
        PoseWithCovarianceStamped(
            header=header("laser"), pose=PoseWithCovariance(pose=Pose(), covariance=covariance)
        ),
        "odom",
    )
    rotated = np.asarray(with_cov.pose.covariance).reshape(6, 6)
    assert rotated[1, 1] == pytest.approx(4.0) and rotated[0, 0] == pytest.approx(0.0, abs=1e-12)
    transform = await buffer.transform(
        TransformStamped(
            header=header("laser"),
            child_frame_id="thing",
            transform=Transform(translation=Vector3(x=1.0), rotation=Quaternion()),
        ),
        "odom",
    )
    assert transform.child_frame_id == "thing" and transform.header.frame_id == "odom"
    assert transform.transform.translation.y == pytest.approx(3.0)
    with pytest.raises(InvalidArgument, match="cannot transform a Header"):
        await buffer.transform(header("laser"), "odom")


async def test_transform_an_array_of_points_in_one_call() -> None:
    buffer = Buffer()
    buffer.set_pose("laser", "odom", 1 * NS, (1.0, 2.0, 0.0, *YAW90))
    points = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    out = await buffer.transform(points, "odom", frame="laser", stamp=Time(sec=1))
    assert out == pytest.approx(np.array([[1.0, 3.0, 0.0], [0.0, 2.0, 0.0], [1.0, 2.0, 1.0]]))
    with pytest.raises(InvalidArgument, match=r"\(N, 3\)"):
        await buffer.transform(np.zeros((3, 2)), "odom", frame="laser")
    with pytest.raises(InvalidArgument, match="needs frame="):
        await buffer.transform(points, "odom")
