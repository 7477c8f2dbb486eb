"""ROS's message_filters synchronization policies, sans-IO: feed ``add(topic, msg)``, get the
tuples it completes.

- :class:`ExactTimePolicy`: message_filters' ExactTime: a tuple per stamp, emitted when every
  topic has a message with that stamp; older incomplete tuples are dropped then, and the oldest
  ones beyond ``queue_size`` as well.
- :class:`ApproximateTimePolicy`: message_filters' ApproximateTime (the C++ policy, the
  "pivot/candidate" algorithm): each emitted set has one message per topic, every message is
  used at most once, sets come out in time order, and a set is emitted only once no later
  arrival can make a tighter one (the age penalty trades optimality for latency).

Stamps are integers (nanoseconds); :func:`header_stamp_ns` reads ``msg.header.stamp``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["ApproximateTimePolicy", "ExactTimePolicy", "StampOf", "header_stamp_ns"]

NS = 1_000_000_000
StampOf = Callable[[Any], int]


def header_stamp_ns(msg: Any) -> int:
    """Nanoseconds of ``msg.header.stamp`` (TypeError for a message without a header)."""
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        raise TypeError(
            f"{type(msg).__name__} has no header.stamp: pass stamp=<function msg -> ns> "
            "to synchronize messages without a header"
        )
    return int(stamp.sec) * NS + int(stamp.nanosec)


def _check_topics(count: int, queue_size: int) -> None:
    if count < 2:
        raise ValueError(f"synchronizing needs at least 2 topics, not {count}")
    if isinstance(queue_size, bool) or not isinstance(queue_size, int) or queue_size < 1:
        raise ValueError(f"queue_size must be an int >= 1, not {queue_size!r}")


class ExactTimePolicy:
    """message_filters' ExactTime policy over ``topics`` topics."""

    def __init__(self, topics: int, queue_size: int = 10, stamp: StampOf = header_stamp_ns):
        _check_topics(topics, queue_size)
        self.topics = topics
        self.queue_size = queue_size
        self.stamp = stamp
        self.dropped = 0  #: incomplete tuples discarded
        self._tuples: dict[int, list[Any]] = {}
        self._last_signal: int | None = None

    def add(self, topic: int, msg: Any) -> list[tuple[Any, ...]]:
        """Add a message of topic ``topic`` (0-based); the tuple it completes, if any."""
        t = self.stamp(msg)
        slots = self._tuples.get(t)
        if slots is None:
            slots = self._tuples[t] = [None] * self.topics
        slots[topic] = msg
        out: list[tuple[Any, ...]] = []
        if all(m is not None for m in slots):
            out.append(tuple(slots))
            self._last_signal = t
            del self._tuples[t]
            for old in sorted(s for s in self._tuples if s <= t):  # older tuples can't complete
                del self._tuples[old]
                self.dropped += 1
        while len(self._tuples) > self.queue_size:
            del self._tuples[min(self._tuples)]
            self.dropped += 1
        return out


class ApproximateTimePolicy:
    """message_filters' ApproximateTime policy over ``topics`` topics.

    ``queue_size``: messages kept per topic (the oldest is dropped beyond it);
    ``max_interval`` (ns, None: unbounded): the largest spread between the oldest and the
    newest stamp of a set; ``age_penalty``: ROS's default 0.1; ``lower_bounds`` (ns per topic):
    the least time between two messages of a topic, which lets a set be proved optimal sooner.
    """

    def __init__(
        self,
        topics: int,
        queue_size: int = 10,
        max_interval: int | None = None,
        *,
        age_penalty: float = 0.1,
        lower_bounds: Sequence[int] | None = None,
        stamp: StampOf = header_stamp_ns,
    ) -> None:
        _check_topics(topics, queue_size)
        if age_penalty < 0:
            raise ValueError(f"age_penalty must be >= 0, not {age_penalty!r}")
        self.topics = topics
        self.queue_size = queue_size
        self.max_interval = max_interval
        self.age_penalty = age_penalty
        self.lower_bounds = list(lower_bounds) if lower_bounds is not None else [0] * topics
        if len(self.lower_bounds) != topics:
            raise ValueError(f"lower_bounds needs one value per topic ({topics})")
        self.stamp = stamp
        self.dropped = 0  #: messages dropped because a topic's queue was full
        self._deques: list[deque[tuple[int, Any]]] = [deque() for _ in range(topics)]
        self._past: list[list[tuple[int, Any]]] = [[] for _ in range(topics)]
        self._has_dropped = [False] * topics
        self._non_empty = 0
        self._candidate: list[tuple[int, Any]] | None = None
        self._candidate_start = 0
        self._candidate_end = 0
        self._pivot: int | None = None
        self._pivot_time = 0
        self._out: list[tuple[Any, ...]] = []

    # -- input -----------------------------------------------------------------------------

    def add(self, topic: int, msg: Any) -> list[tuple[Any, ...]]:
        """Add a message of topic ``topic`` (0-based); the sets it lets out, in time order."""
        q = self._deques[topic]
        q.append((self.stamp(msg), msg))
        if len(q) == 1:
            self._non_empty += 1
            if self._non_empty == self.topics:
                self._process()
        if len(q) + len(self._past[topic]) > self.queue_size:
            self._non_empty = 0  # cancel the ongoing candidate search; recount from scratch
            for i in range(self.topics):
                self._recover(i)
            q.popleft()  # drop the oldest message of the offending topic
            self.dropped += 1
            self._has_dropped[topic] = True
            if self._pivot is not None:
                self._candidate = None
                self._pivot = None
                self._process()
        out, self._out = self._out, []
        return out

    # -- moves between the deques and the past ---------------------------------------------

    def _recover(self, i: int, count: int | None = None) -> None:
        past, q = self._past[i], self._deques[i]
        n = len(past) if count is None else count
        for _ in range(n):
            q.appendleft(past.pop())
        if q:
            self._non_empty += 1

    def _recover_and_delete(self, i: int) -> None:
        past, q = self._past[i], self._deques[i]
        while past:
            q.appendleft(past.pop())
        q.popleft()
        if q:
            self._non_empty += 1

    def _delete_front(self, i: int) -> None:
        q = self._deques[i]
        q.popleft()
        if not q:
            self._non_empty -= 1

    def _move_front_to_past(self, i: int) -> None:
        q = self._deques[i]
        self._past[i].append(q.popleft())
        if not q:
            self._non_empty -= 1

    def _make_candidate(self) -> None:
        self._candidate = [q[0] for q in self._deques]
        for past in self._past:
            past.clear()

    def _publish_candidate(self) -> None:
        assert self._candidate is not None
        self._out.append(tuple(msg for _, msg in self._candidate))
        self._candidate = None
        self._pivot = None
        self._non_empty = 0
        for i in range(self.topics):
            self._recover_and_delete(i)

    # -- the boundaries of the current interval ----------------------------------------------

    def _boundary(self, times: list[int], end: bool) -> tuple[int, int]:
        """(index, time) of the newest (``end``) or oldest time; ties as in message_filters."""
        index, best = 0, times[0]
        for i in range(1, len(times)):
            if (times[i] < best) != end:
                index, best = i, times[i]
        return index, best

    def _virtual_time(self, i: int) -> int:
        q = self._deques[i]
        if q:
            return q[0][0]
        last = self._past[i][-1][0]  # there is a candidate, so the past is not empty
        return max(last + self.lower_bounds[i], self._pivot_time)

    def _provably_optimal(self, end_time: int) -> bool:
        """No later set can beat the candidate: any must contain [pivot_time, end_time]."""
        gap = (end_time - self._candidate_end) * (1 + self.age_penalty)
        return gap >= self._pivot_time - self._candidate_start

    # -- the search ----------------------------------------------------------------------------

    def _process(self) -> None:
        while self._non_empty == self.topics:
            fronts = [q[0][0] for q in self._deques]
            end_index, end_time = self._boundary(fronts, end=True)
            start_index, start_time = self._boundary(fronts, end=False)
            for i in range(self.topics):
                if i != end_index:
                    self._has_dropped[i] = False
            if self._pivot is None:
                limit = self.max_interval
                too_wide = limit is not None and end_time - start_time > limit
                if too_wide or self._has_dropped[end_index]:
                    self._delete_front(start_index)
                    continue
                self._make_candidate()
                self._candidate_start, self._candidate_end = start_time, end_time
                self._pivot, self._pivot_time = end_index, end_time
                self._move_front_to_past(start_index)
            else:
                if end_time - self._candidate_end < start_time - self._candidate_start:
                    self._make_candidate()  # a better candidate; the pivot stays
                    self._candidate_start, self._candidate_end = start_time, end_time
                self._move_front_to_past(start_index)
            if start_index == self._pivot or self._provably_optimal(end_time):
                self._publish_candidate()
            elif self._non_empty < self.topics:
                self._virtual_search()

    def _virtual_search(self) -> None:
        """Use the rate bounds to try to prove the candidate optimal before more messages come."""
        moves = [0] * self.topics
        while True:
            times = [self._virtual_time(i) for i in range(self.topics)]
            _, end_time = self._boundary(times, end=True)
            start_index, start_time = self._boundary(times, end=False)
            if self._provably_optimal(end_time):
                self._publish_candidate()
                return
            if end_time - self._candidate_end < start_time - self._candidate_start:
                self._non_empty = 0  # not provable now: undo the virtual moves
                for i in range(self.topics):
                    self._recover(i, moves[i])
                return
            self._move_front_to_past(start_index)
            moves[start_index] += 1
