"""The transform tree without I/O (tf2's ``BufferCore``): insertion with tf2's checks, the walk
through the common parent, the latest common time, and the frames report.

Frames are plain strings; each child frame has a :class:`~aiorobo.tf._cache.TimeCache` (or a
:class:`~aiorobo.tf._cache.StaticCache`) of its transforms to its parent. A lookup walks from
the source frame up to the root, then from the target frame up until it meets that path, and
composes the transforms on the way (7-tuples, see :mod:`aiorobo.tf._math`).

Bad input is refused with tf2's log line (``TF_SELF_TRANSFORM``, ``TF_NO_FRAME_ID``,
``TF_NAN_INPUT``, ``TF_DENORMALIZED_QUATERNION``, ``TF_OLD_DATA``, ``TF_REPEATED_DATA``...),
logged once per source and kind so that a broken broadcaster does not flood the log, and
counted in :attr:`BufferCore.rejected`; nothing else in the buffer is touched.
"""

from __future__ import annotations

import logging
import math
from collections import Counter
from collections.abc import Iterable
from typing import Any

from aiorobo.tf._cache import Insert, StaticCache, TimeCache, format_time
from aiorobo.tf._errors import ConnectivityError, ExtrapolationError, InvalidArgument, LookupError
from aiorobo.tf._math import IDENTITY, Pose7, compose, inverse
from aiorobo.tf._messages import checked_pose

__all__ = ["MAX_GRAPH_DEPTH", "BufferCore"]

#: tf2's bound on the depth of a walk: deeper means a loop
MAX_GRAPH_DEPTH = 1000
_NS = 1_000_000_000
_NO_TIME = 1 << 126
#: tf2's tolerance on |q|^2 - 1
_QUATERNION_TOLERANCE = 10e-3
DEFAULT_AUTHORITY = "default_authority"
_STORED = Insert.STORED


class BufferCore:
    """Storage and lookups of a transform tree (see the module docstring).

    ``cache_time`` (seconds) bounds how much history each dynamic frame keeps.
    """

    def __init__(self, cache_time: float = 10.0, *, logger: logging.Logger | None = None) -> None:
        if not cache_time > 0:
            raise InvalidArgument(f"cache_time must be positive (seconds), not {cache_time!r}")
        self.cache_time = float(cache_time)
        #: cache_time in nanoseconds
        self.cache_ns = round(cache_time * _NS)
        self._frames: dict[str, TimeCache | StaticCache] = {}
        self._names: dict[str, None] = {}  # every frame seen, as child or parent, in order
        self._authority: dict[str, str] = {}
        self._parents: dict[str, str] = {}  # each child's parent in its last stored transform
        self._logged: set[tuple[str, ...]] = set()
        self.logger = logger or logging.getLogger("aiorobo.tf")
        #: refused transforms by reason (``"TF_OLD_DATA"``, ``"TF_NAN_INPUT"``...)
        self.rejected: Counter[str] = Counter()
        #: transforms stored since the buffer was made
        self.stored = 0

    # -- insertion ---------------------------------------------------------------------------

    def set_transform(
        self, transform: Any, authority: str = DEFAULT_AUTHORITY, is_static: bool = False
    ) -> bool:
        """Store one ``geometry_msgs/TransformStamped``; False (and a log line) if refused."""
        stored = self._insert_message(transform, authority, is_static)
        self._changed()
        return stored

    def set_transforms(
        self, transforms: Iterable[Any], authority: str = DEFAULT_AUTHORITY, is_static: bool = False
    ) -> int:
        """Store several transforms (a ``TFMessage``'s list); how many were stored.

        The ingest hot path: a transform to an existing frame, with the parent it had, valid
        and newer than the frame's data, is stored without any other call; anything else
        takes :meth:`_insert`'s full checks."""
        frames = self._frames
        parents = self._parents
        authorities = self._authority
        stored_now = 0
        count = 0
        for t in transforms:
            header = t.header
            stamp = header.stamp
            transform = t.transform
            v = transform.translation
            q = transform.rotation
            child = t.child_frame_id
            parent = header.frame_id
            x, y, z = v.x, v.y, v.z
            qx, qy, qz, qw = q.x, q.y, q.z, q.w
            ns = stamp.sec * _NS + stamp.nanosec
            cache = frames.get(child)
            if (
                cache is None
                or cache.static is not is_static
                or parents.get(child) != parent
                or not ns
                or not abs(qx * qx + qy * qy + qz * qz + qw * qw - 1.0) < _QUATERNION_TOLERANCE
                or x != x  # NaN
                or y != y
                or z != z
            ):
                count += self._insert(
                    child, parent, ns, (x, y, z, qx, qy, qz, qw), authority, is_static
                )
                continue
            result = cache.insert(ns, parent, (x, y, z, qx, qy, qz, qw))
            if result is _STORED:
                authorities[child] = authority
                stored_now += 1
            else:
                self._refused(result, child, parent, ns, authority, cache)
        self.stored += stored_now
        self._changed()
        return count + stored_now

    def set_pose(
        self,
        child: str,
        parent: str,
        stamp_ns: int,
        pose: Iterable[float],
        authority: str = DEFAULT_AUTHORITY,
        is_static: bool = False,
    ) -> bool:
        """Store the pose ``(tx, ty, tz, qx, qy, qz, qw)`` of ``child`` in ``parent``.

        The values are stored as Python floats (ints and numpy scalars are converted), as a
        message's fields hold them: lookups build their messages from them unvalidated."""
        values = checked_pose(pose, stamp_ns, parent, child)
        stored = self._insert(child, parent, stamp_ns, values, authority, is_static)
        self._changed()
        return stored

    def _insert_message(self, t: Any, authority: str, is_static: bool) -> bool:
        header = t.header
        stamp = header.stamp
        transform = t.transform
        v = transform.translation
        q = transform.rotation
        return self._insert(
            t.child_frame_id,
            header.frame_id,
            stamp.sec * _NS + stamp.nanosec,
            (v.x, v.y, v.z, q.x, q.y, q.z, q.w),
            authority,
            is_static,
        )

    def _insert(
        self, child: str, parent: str, stamp: int, pose: Pose7, authority: str, is_static: bool
    ) -> bool:
        """One transform with every check of tf2's ``setTransformImpl``."""
        if child[:1] == "/" or parent[:1] == "/":
            child, parent = self._strip_slashes(child, parent, authority)
        if child == parent or not child or not parent:
            return self._refuse_frames(child, parent, authority)
        x, y, z, qx, qy, qz, qw = pose
        if not abs(qx * qx + qy * qy + qz * qz + qw * qw - 1.0) < _QUATERNION_TOLERANCE or (
            math.isnan(x) or math.isnan(y) or math.isnan(z)
        ):
            return self._refuse_values(child, pose, authority)
        cache = self._frames.get(child)
        if cache is None or cache.static is not is_static:
            cache = StaticCache() if is_static else TimeCache(self.cache_ns)
            self._frames[child] = cache
            self._names.setdefault(child)
            self._names.setdefault(parent)
        result = cache.insert(stamp, parent, pose)
        if result is not _STORED:
            self._refused(result, child, parent, stamp, authority, cache)
            return False
        self._authority[child] = authority
        self.stored += 1
        previous = self._parents.get(child)
        if previous != parent:
            self._parents[child] = parent
            self._parent_changed(child, previous, parent, authority)
        if stamp == 0 and not is_static:
            self._warn_once(
                ("TF_ZERO_STAMP", child, authority),
                'TF_ZERO_STAMP: transform for frame %s (parent %s) from authority "%s" has '
                "a stamp of zero; stored at time 0 as tf2 does (it is older than any "
                "timestamped data; did the broadcaster forget header.stamp?)",
                child,
                parent,
                authority,
            )
        return True

    def _refused(
        self,
        result: Insert,
        child: str,
        parent: str,
        stamp: int,
        authority: str,
        cache: TimeCache | StaticCache,
    ) -> None:
        if result is Insert.OLD:
            self.rejected["TF_OLD_DATA"] += 1
            self._warn_once(
                ("TF_OLD_DATA", child, authority),
                "TF_OLD_DATA ignoring data from the past for frame %s at time %s according to "
                "authority %s (older than the newest %s minus cache_time %.3f s)",
                child,
                format_time(stamp),
                authority,
                format_time(cache.latest_stamp()),
                self.cache_time,
            )
        else:
            self.rejected["TF_REPEATED_DATA"] += 1
            self._warn_once(
                ("TF_REPEATED_DATA", child, authority),
                "TF_REPEATED_DATA ignoring data with redundant timestamp for frame %s (parent %s) "
                "at time %s according to authority %s",
                child,
                parent,
                format_time(stamp),
                authority,
            )

    def _strip_slashes(self, child: str, parent: str, authority: str) -> tuple[str, str]:
        self._warn_once(
            ("TF_LEADING_SLASH", child, parent, authority),
            'TF_LEADING_SLASH: frame ids "%s" -> "%s" from authority "%s": tf2 frame ids do not '
            "start with '/'; the slash is stripped",
            parent,
            child,
            authority,
        )
        return child.removeprefix("/"), parent.removeprefix("/")

    def _refuse_frames(self, child: str, parent: str, authority: str) -> bool:
        if child == parent and child:
            code = "TF_SELF_TRANSFORM"
            text = (
                'TF_SELF_TRANSFORM: Ignoring transform from authority "%s" with frame_id and '
                'child_frame_id "%s" because they are the same'
            )
            args: tuple[str, ...] = (authority, child)
        elif not child:
            code = "TF_NO_CHILD_FRAME_ID"
            text = 'TF_NO_CHILD_FRAME_ID: Ignoring transform from authority "%s" because ' + (
                "child_frame_id not set"
            )
            args = (authority,)
        else:
            code = "TF_NO_FRAME_ID"
            text = (
                'TF_NO_FRAME_ID: Ignoring transform with child_frame_id "%s"  from authority '
                '"%s" because frame_id not set'
            )
            args = (child, authority)
        self.rejected[code] += 1
        self._error_once((code, authority), text, *args)
        return False

    def _refuse_values(self, child: str, pose: Pose7, authority: str) -> bool:
        values = " ".join(f"{v:f}" for v in pose[:3]), " ".join(f"{v:f}" for v in pose[3:])
        if any(math.isnan(v) for v in pose):
            self.rejected["TF_NAN_INPUT"] += 1
            self._error_once(
                ("TF_NAN_INPUT", authority),
                'TF_NAN_INPUT: Ignoring transform for child_frame_id "%s" from authority "%s" '
                "because of a nan value in the transform (%s) (%s)",
                child,
                authority,
                *values,
            )
        else:
            self.rejected["TF_DENORMALIZED_QUATERNION"] += 1
            self._error_once(
                ("TF_DENORMALIZED_QUATERNION", authority),
                'TF_DENORMALIZED_QUATERNION: Ignoring transform for child_frame_id "%s" from '
                'authority "%s" because of an invalid quaternion in the transform (%s)',
                child,
                authority,
                values[1],
            )
        return False

    def _parent_changed(self, child: str, old: str | None, new: str, authority: str) -> None:
        self._names.setdefault(new)
        if old is not None:
            self._warn_once(
                ("TF_REPARENT", child, new),
                'TF_REPARENT: frame "%s" had parent "%s", now "%s" (authority "%s"): a frame has '
                "one parent at a time; the newest data wins, older stamps keep the old parent",
                child,
                old,
                new,
                authority,
            )
        frame: str | None = new
        for _ in range(MAX_GRAPH_DEPTH):
            cache = self._frames.get(frame) if frame is not None else None
            if cache is None or not len(cache):
                return
            frame = cache.latest()[1]
            if frame == child:
                self._warn_once(
                    ("TF_LOOP", child, new),
                    'TF_LOOP: frame "%s" -> parent "%s" (authority "%s") closes a loop in the '
                    "tree; lookups through it raise LookupError until a transform breaks it",
                    child,
                    new,
                    authority,
                )
                return

    def _warn_once(self, key: tuple[str, ...], text: str, *args: object) -> None:
        if key not in self._logged:
            self._logged.add(key)
            self.logger.warning(text, *args)

    def _error_once(self, key: tuple[str, ...], text: str, *args: object) -> None:
        if key not in self._logged:
            self._logged.add(key)
            self.logger.error(text, *args)

    def _changed(self) -> None:
        """Called after every insertion batch (the waiting layer wakes its waiters here)."""

    def clear(self) -> None:
        """Forget every transform (the frames stay known, as tf2's ``clear``)."""
        for cache in self._frames.values():
            cache.clear()
        self._changed()

    # -- lookups -----------------------------------------------------------------------------

    def lookup_pose(self, target: str, source: str, time_ns: int = 0) -> tuple[Pose7, int]:
        """The pose of ``source`` in ``target`` at ``time_ns`` (0: the latest common time) and
        the time it is for; raises tf2's errors. The hot path: plain tuples."""
        if target == source:  # tf2 answers the identity first, even for an unknown frame
            if type(target) is not str:
                self.validate_frame_id("lookupTransform argument target_frame", target)
            if time_ns == 0:
                cache = self._frames.get(target)
                time_ns = cache.latest_stamp() if cache is not None and len(cache) else 0
            return IDENTITY, time_ns
        names = self._names
        if target not in names or source not in names:
            self.validate_frame_id("lookupTransform argument target_frame", target)
            self.validate_frame_id("lookupTransform argument source_frame", source)
        if time_ns == 0:
            time_ns = self.latest_common_time(target, source)
        return self._walk(target, source, time_ns), time_ns

    def validate_frame_id(self, argument: str, frame: str) -> None:
        """tf2's ``validateFrameId``: InvalidArgument for an empty id or a leading '/',
        LookupError for an unknown frame (``argument`` names the caller's argument)."""
        if not isinstance(frame, str):
            raise InvalidArgument(f"{argument}: a frame id is a string, not {frame!r}")
        if not frame:
            raise InvalidArgument(
                f'Invalid argument "{frame}" passed to {argument} - in tf2 frame_ids cannot be '
                "empty"
            )
        if frame[0] == "/":
            raise InvalidArgument(
                f'Invalid argument "{frame}" passed to {argument} - in tf2 frame_ids cannot '
                "start with a '/'"
            )
        if frame not in self._names:
            raise LookupError(f'"{frame}" passed to {argument} does not exist. ')

    def _walk(self, target: str, source: str, time: int) -> Pose7:
        frames = self._frames
        frame = source
        top = source
        extrapolation = ""
        to_top: Pose7 | None = None
        depth = 0
        while True:  # from the source up to its root (or to the target)
            if frame == target:
                return to_top or IDENTITY
            cache = frames.get(frame)
            if cache is None:
                top = frame
                break
            sample = cache.accumulate(time, to_top)
            if sample is None:
                top = frame
                extrapolation = cache.error(time)
                break
            frame, to_top = sample
            depth += 1
            if depth > MAX_GRAPH_DEPTH:
                raise self._loop_error()
        frame = target
        target_to_top: Pose7 | None = None
        depth = 0
        while frame != top:  # from the target up until the source's path
            if frame == source:
                return inverse(target_to_top) if target_to_top is not None else IDENTITY
            cache = frames.get(frame)
            if cache is None:
                break
            sample = cache.accumulate(time, target_to_top)
            if sample is None:
                raise ExtrapolationError(
                    f"{cache.error(time)}, when looking up transform from frame [{source}] to "
                    f"frame [{target}]"
                )
            frame, target_to_top = sample
            depth += 1
            if depth > MAX_GRAPH_DEPTH:
                raise self._loop_error()
        if frame != top:
            if extrapolation:
                raise ExtrapolationError(
                    f"{extrapolation}, when looking up transform from frame [{source}] to frame "
                    f"[{target}]"
                )
            raise self._connectivity_error(source, target)
        if target_to_top is None:
            return to_top or IDENTITY
        back = inverse(target_to_top)
        return compose(back, to_top) if to_top is not None else back

    def _connectivity_error(self, source: str, target: str) -> ConnectivityError:
        return ConnectivityError(
            f"Could not find a connection between '{target}' and '{source}' because they are "
            "not part of the same tree.Tf has two or more unconnected trees."
        )

    def _loop_error(self) -> LookupError:
        return LookupError(
            "The tf tree is invalid because it contains a loop.\n" + self.all_frames_as_string()
        )

    def latest_common_time(self, target: str, source: str) -> int:
        """tf2's ``getLatestCommonTime``: the newest time at which every dynamic link between
        the frames has data (0 when every link is static); ns."""
        frames = self._frames
        if source == target:
            cache = frames.get(source)
            return cache.latest_stamp() if cache is not None and len(cache) else 0
        chain: list[tuple[int, str]] = []
        frame = source
        common = _NO_TIME
        for _ in range(MAX_GRAPH_DEPTH + 1):
            cache = frames.get(frame)
            if cache is None or not len(cache):
                break
            stamp, parent = cache.latest()
            if stamp and stamp < common:
                common = stamp
            chain.append((stamp, parent))
            frame = parent
            if frame == target:
                return 0 if common == _NO_TIME else common
        else:
            raise self._loop_error()
        parents = {parent for _, parent in chain}
        frame = target
        common = _NO_TIME
        common_parent = None
        for _ in range(MAX_GRAPH_DEPTH + 1):
            cache = frames.get(frame)
            if cache is None or not len(cache):
                break
            stamp, parent = cache.latest()
            if stamp and stamp < common:
                common = stamp
            if parent in parents:
                common_parent = parent
                break
            frame = parent
            if frame == source:
                return 0 if common == _NO_TIME else common
        else:
            raise self._loop_error()
        if common_parent is None:
            raise self._connectivity_error(source, target)
        for stamp, parent in chain:
            if stamp and stamp < common:
                common = stamp
            if parent == common_parent:
                break
        return 0 if common == _NO_TIME else common

    def can_transform_pose(self, target: str, source: str, time_ns: int = 0) -> str | None:
        """None when :meth:`lookup_pose` would succeed, else the error message it would
        raise."""
        try:
            self.lookup_pose(target, source, time_ns)
        except (LookupError, ConnectivityError, ExtrapolationError, InvalidArgument) as error:
            return str(error)
        return None

    # -- the frames report -------------------------------------------------------------------

    def frame_names(self) -> list[str]:
        """Every frame seen, as a child or as a parent (tf2's ``getAllFrameNames``)."""
        return list(self._names)

    def has_frame(self, frame: str) -> bool:
        """True when ``frame`` was seen (tf2's ``_frameExists``)."""
        return frame in self._names

    def parent_of(self, frame: str, time_ns: int = 0) -> str | None:
        """The parent of ``frame`` at ``time_ns`` (None for a root or an unknown frame)."""
        cache = self._frames.get(frame)
        return cache.parent(time_ns) if cache is not None else None

    def frames_table(self) -> list[dict[str, Any]]:
        """One row per child frame with data: name, parent, broadcaster, rate (Hz), newest and
        oldest stamps (ns), number of samples, static."""
        rows = []
        for name, cache in self._frames.items():
            if not len(cache):
                continue
            latest, oldest = cache.latest_stamp(), cache.oldest_stamp()
            span = latest - oldest
            rows.append(
                {
                    "frame": name,
                    "parent": cache.latest()[1],
                    "broadcaster": self._authority.get(name, "no recorded authority"),
                    "rate": len(cache) * 1e9 / (span if span > 100_000 else 100_000),
                    "most_recent_transform": latest,
                    "oldest_transform": oldest,
                    "buffer_length": span / _NS,
                    "samples": len(cache),
                    "static": cache.static,
                }
            )
        return rows

    def all_frames(self) -> dict[str, dict[str, Any]]:
        """The frames report as a structure: ``{child: row}`` with the rows of
        :meth:`frames_table` (the same facts as :meth:`all_frames_as_yaml`)."""
        return {row["frame"]: row for row in self.frames_table()}

    def all_frames_as_string(self) -> str:
        """tf2's ``allFramesAsString``: ``Frame X exists with parent Y.`` per line."""
        return "".join(
            f"Frame {row['frame']} exists with parent {row['parent']}.\n"
            for row in self.frames_table()
        )

    def all_frames_as_yaml(self, current_time_ns: int = 0) -> str:
        """tf2's ``allFramesAsYAML`` text (with ``transform_delay`` when a current time is
        given)."""
        rows = self.frames_table()
        if not self._names:
            return "[]"
        lines = []
        for row in rows:
            lines += [
                f"{row['frame']}: ",
                f"  parent: '{row['parent']}'",
                f"  broadcaster: '{row['broadcaster']}'",
                f"  rate: {row['rate']:.3f}",
                f"  most_recent_transform: {format_time(row['most_recent_transform'])}",
                f"  oldest_transform: {format_time(row['oldest_transform'])}",
            ]
            if current_time_ns:
                delay = (current_time_ns - row["most_recent_transform"]) / _NS
                lines.append(f"  transform_delay: {delay:.3f}")
            lines.append(f"  buffer_length: {row['buffer_length']:.3f}")
        return "".join(line + "\n" for line in lines)
