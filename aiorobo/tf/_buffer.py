"""The asyncio/trio face of the transform tree: :class:`Buffer`.

A waiting lookup tries once; when the transform is not there yet it sleeps on an event that
the next insertion sets (tf2's ``testTransformableRequests``, without threads or polling),
tries again, and gives up with :class:`TransformTimeout` after ``timeout`` seconds (wall
clock). Cancelling the task that waits (a cancel scope, a task group) ends the wait cleanly.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from typing import Any

import anyio
import anyio.lowlevel
import numpy as np

from aiorobo.tf._core import BufferCore
from aiorobo.tf._errors import (
    ConnectivityError,
    ExtrapolationError,
    InvalidArgument,
    LookupError,
    TransformError,
    TransformTimeout,
)
from aiorobo.tf._geometry import do_transform, frame_and_stamp, transform_points
from aiorobo.tf._math import Pose7, compose
from aiorobo.tf._messages import timeout_seconds, to_ns, trusted_transform_stamped

__all__ = ["Buffer"]

#: errors that more data can cure (a waiting lookup waits on them)
_WAITABLE = (LookupError, ConnectivityError, ExtrapolationError)


class _Hopeless(Exception):
    """A lookup that no future data can make succeed (carries its error)."""

    def __init__(self, error: TransformError) -> None:
        super().__init__(str(error))
        self.error = error


class Buffer(BufferCore):
    """tf2's Buffer for coroutines: ``Buffer(cache_time=10.0)``.

    Fill it with a :class:`~aiorobo.tf.TransformListener` (or ``set_transform`` calls), then
    ``await buffer.lookup_transform("map", "base_link", stamp, timeout=1.0)``. Times are None
    (the latest common time, tf2's ``Time(0)``), a ``builtin_interfaces/Time`` or seconds;
    timeouts are seconds or a ``Duration``. Lookups return sealed ``TransformStamped``
    messages (``model_copy()`` for a mutable one). Insert from the event loop's thread.
    """

    def __init__(self, cache_time: float = 10.0, **options: Any) -> None:
        super().__init__(cache_time, **options)
        self._event: anyio.Event | None = None
        self._event_loop: object = None  # the event loop the event belongs to

    def _changed(self) -> None:
        event = self._event
        if event is not None:
            self._event = None
            event.set()

    async def _next_change(self) -> None:
        """Sleep until the next insertion (one event shared by every waiter of this loop)."""
        event = self._event
        token = anyio.lowlevel.current_token()
        if event is None or self._event_loop != token:
            event = self._event = anyio.Event()
            self._event_loop = token
        await event.wait()

    # -- waiting -----------------------------------------------------------------------------

    async def _wait(
        self,
        attempt: Callable[[], tuple[Pose7, int]],
        timeout: float,
        what: str,
        first: TransformError | None = None,
    ) -> tuple[Pose7, int]:
        """Try ``attempt`` (unless ``first`` is the error it just raised), then again after
        each insertion until it succeeds or ``timeout`` seconds pass."""
        last: TransformError
        if first is not None:
            last = first
        else:
            try:
                return attempt()
            except _WAITABLE as error:
                last = error
            except _Hopeless as hopeless:
                raise hopeless.error from None
        if timeout <= 0:
            raise last
        with anyio.move_on_after(timeout):
            while True:
                await self._next_change()
                try:
                    return attempt()
                except _WAITABLE as error:
                    last = error
                except _Hopeless as hopeless:
                    raise hopeless.error from None
        raise TransformTimeout(
            f"Timed out after {timeout:g} s waiting for the transform {what}: {last}", last
        )

    def _too_old(self, target: str, source: str, time_ns: int) -> Callable[[], tuple[Pose7, int]]:
        """A lookup that also fails at once when ``time_ns`` can never come back (older than
        the latest common time minus cache_time, as tf2 decides)."""

        def attempt() -> tuple[Pose7, int]:
            try:
                return self.lookup_pose(target, source, time_ns)
            except ExtrapolationError as error:
                if self._hopeless(error, target, source, time_ns):
                    raise _Hopeless(error) from None
                raise

        return attempt

    def _hopeless(self, error: TransformError, target: str, source: str, time_ns: int) -> bool:
        """True when no future data can cure ``error``: ``time_ns`` is older than the latest
        common time minus cache_time (tf2's test)."""
        if not time_ns or not isinstance(error, ExtrapolationError):
            return False
        if "into the past" not in str(error):
            return False
        latest = self.latest_common_time(target, source)
        return bool(latest) and time_ns + self.cache_ns < latest

    async def lookup_transform(
        self, target_frame: str, source_frame: str, time: Any = None, timeout: Any = 1.0
    ) -> Any:
        """The transform from ``source_frame`` to ``target_frame`` at ``time`` (a
        ``TransformStamped`` with ``header.frame_id = target_frame``), waiting up to
        ``timeout`` seconds for the data that completes the chain."""
        time_ns = to_ns(time)
        seconds = timeout_seconds(timeout)
        try:  # the data is usually there: no closure, no wait machinery
            pose, stamp = self.lookup_pose(target_frame, source_frame, time_ns)
        except _WAITABLE as error:
            if self._hopeless(error, target_frame, source_frame, time_ns):
                raise
            pose, stamp = await self._wait(
                self._too_old(target_frame, source_frame, time_ns),
                seconds,
                f"from [{source_frame}] to [{target_frame}]",
                first=error,
            )
        return trusted_transform_stamped(pose, stamp, target_frame, source_frame)

    def lookup_transform_core(self, target_frame: str, source_frame: str, time: Any = None) -> Any:
        """:meth:`lookup_transform` without waiting (tf2_ros's name): raises at once."""
        pose, stamp = self.lookup_pose(target_frame, source_frame, to_ns(time))
        return trusted_transform_stamped(pose, stamp, target_frame, source_frame)

    def _full(
        self, target: str, target_ns: int, source: str, source_ns: int, fixed: str
    ) -> Callable[[], tuple[Pose7, int]]:
        def attempt() -> tuple[Pose7, int]:
            for argument, frame in (("target_frame", target), ("source_frame", source)):
                self.validate_frame_id(f"lookupTransform argument {argument}", frame)
            self.validate_frame_id("lookupTransform argument fixed_frame", fixed)
            in_fixed, _ = self.lookup_pose(fixed, source, source_ns)
            to_target, stamp = self.lookup_pose(target, fixed, target_ns)
            return compose(to_target, in_fixed), stamp

        return attempt

    async def lookup_transform_full(
        self,
        target_frame: str,
        target_time: Any,
        source_frame: str,
        source_time: Any,
        fixed_frame: str,
        timeout: Any = 1.0,
    ) -> Any:
        """Time travel (tf2's advanced lookup): ``source_frame`` at ``source_time`` into
        ``target_frame`` at ``target_time``, through ``fixed_frame`` that does not move."""
        attempt = self._full(
            target_frame, to_ns(target_time), source_frame, to_ns(source_time), fixed_frame
        )
        pose, stamp = await self._wait(
            attempt,
            timeout_seconds(timeout),
            f"from [{source_frame}] to [{target_frame}] through [{fixed_frame}]",
        )
        return trusted_transform_stamped(pose, stamp, target_frame, source_frame)

    def can_transform(
        self,
        target_frame: str,
        source_frame: str,
        time: Any = None,
        return_debug_tuple: bool = False,
    ) -> Any:
        """True when the lookup would succeed now (with ``return_debug_tuple``: ``(ok,
        reason)``, as tf2_ros). Does not wait: see :meth:`wait_for_transform`."""
        if target_frame == source_frame:
            error = None
        else:
            for argument, frame in (("target_frame", target_frame), ("source_frame", source_frame)):
                if not frame or frame[0] == "/":
                    self.validate_frame_id(f"canTransform argument {argument}", frame)
            error = self.can_transform_pose(target_frame, source_frame, to_ns(time))
        if return_debug_tuple:
            return error is None, error or ""
        return error is None

    def can_transform_full(
        self,
        target_frame: str,
        target_time: Any,
        source_frame: str,
        source_time: Any,
        fixed_frame: str,
    ) -> bool:
        """True when :meth:`lookup_transform_full` would succeed now."""
        attempt = self._full(
            target_frame, to_ns(target_time), source_frame, to_ns(source_time), fixed_frame
        )
        try:
            attempt()
        except _WAITABLE:
            return False
        return True

    async def wait_for_transform(
        self, target_frame: str, source_frame: str, time: Any = None, timeout: Any = 1.0
    ) -> bool:
        """Wait until the transform is available (True) or ``timeout`` passes (False)."""
        try:
            await self.lookup_transform(target_frame, source_frame, time, timeout)
        except (TransformTimeout, *_WAITABLE):
            return False
        return True

    # -- transforming data -------------------------------------------------------------------

    async def transform(
        self,
        obj: Any,
        target_frame: str,
        timeout: Any = 1.0,
        *,
        frame: str | None = None,
        stamp: Any = None,
    ) -> Any:
        """``obj`` expressed in ``target_frame`` at its own stamp, waiting for the transform.

        ``obj`` is a ``PointStamped``, ``Vector3Stamped``, ``PoseStamped``,
        ``PoseWithCovarianceStamped`` or ``TransformStamped`` (a new message comes back), or an
        ``(N, 3)`` numpy array of points in ``frame`` at ``stamp`` (a new float64 array; one
        vectorized call for the whole batch).
        """
        if isinstance(obj, np.ndarray) or frame is not None:
            if frame is None:
                raise InvalidArgument("transforming an array needs frame= (the points' frame)")
            time_ns = to_ns(stamp)
            pose, _ = await self._wait(
                self._too_old(target_frame, frame, time_ns),
                timeout_seconds(timeout),
                f"from [{frame}] to [{target_frame}]",
            )
            return transform_points(obj, pose)
        source, when = frame_and_stamp(obj)
        transform = await self.lookup_transform(target_frame, source, when, timeout)
        return do_transform(obj, transform)

    async def transform_full(
        self,
        obj: Any,
        target_frame: str,
        target_time: Any,
        fixed_frame: str,
        timeout: Any = 1.0,
    ) -> Any:
        """``obj`` (at its stamp) into ``target_frame`` at ``target_time`` via
        ``fixed_frame`` (tf2_ros's ``transform_full``)."""
        source, when = frame_and_stamp(obj)
        transform = await self.lookup_transform_full(
            target_frame, target_time, source, when, fixed_frame, timeout
        )
        return do_transform(obj, transform)

    # -- watching ----------------------------------------------------------------------------

    def watch(self, target_frame: str, source_frame: str) -> AsyncIterator[Any]:
        """``async for t in buffer.watch("map", "base_link")``: the latest transform each
        time it changes (a new stamp or value), waiting while it is unavailable."""
        for argument, frame in (("target_frame", target_frame), ("source_frame", source_frame)):
            if not frame or frame[0] == "/":
                self.validate_frame_id(f"watch argument {argument}", frame)
        return self._watch(target_frame, source_frame)

    async def _watch(self, target: str, source: str) -> AsyncIterator[Any]:
        last: tuple[Pose7, int] | None = None
        while True:
            try:
                current: tuple[Pose7, int] | None = self.lookup_pose(target, source, 0)
            except _WAITABLE:
                current = None
            if current is not None and current != last:
                last = current
                yield trusted_transform_stamped(current[0], current[1], target, source)
            await self._next_change()
