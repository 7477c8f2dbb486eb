"""The flight recorder: every message a test's contexts published, and every injected fault,
kept in memory and written as an MCAP bag only when asked (a failing test).

Messages are kept by reference (they are sealed when published, so nothing can change them
afterwards) with their clock time; the bag gets each topic with its type's definition and
hash, and the injected faults as a topic of their own, :data:`FAULTS_TOPIC` (``std_msgs/String``
lines such as ``applied partition ['/a'] | ['/b']`` or ``dropped /scan #12 (...)``), so that
Foxglove, ``aiorobo bag info`` and rosbags read the bag like any other.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path
from typing import Any

from aiorobo.clock import Clock
from aiorobo.transport._base import Sample
from aiorobo.transport._graph import EndpointInfo

__all__ = ["FAULTS_TOPIC", "MAX_RECORDED", "FlightRecorder"]

#: the topic the injected faults are written on
FAULTS_TOPIC = "/aiorobo/faults"
#: the recorder keeps the newest this many messages (a long test's oldest ones go)
MAX_RECORDED = 200_000


class FlightRecorder:
    """Messages and fault events of one test, in the order they happened."""

    def __init__(self, clock: Clock, limit: int = MAX_RECORDED) -> None:
        self.clock = clock
        #: (clock ns, topic, endpoint info, payload or text); payload None marks a fault line
        self.entries: deque[tuple[int, str, EndpointInfo | None, Any]] = deque(maxlen=limit)

    def message(self, topic: str, info: EndpointInfo, sample: Sample) -> None:
        """Keep one published message (at the clock's time now)."""
        self.entries.append((self.clock.now_ns(), topic, info, sample[0]))

    def fault(self, now_ns: int, text: str) -> None:
        """Keep one fault event."""
        self.entries.append((now_ns, FAULTS_TOPIC, None, text))

    def __len__(self) -> int:
        return len(self.entries)

    def write(self, directory: str | Path) -> Path:
        """Write everything kept as a bag in ``directory`` (replaced if it exists); returns
        the directory."""
        import shutil

        from aiorobo.bag import BagWriter, type_definition
        from aiorobo.codec import serialize
        from interfaces.std_msgs.msg import String

        path = Path(directory)
        if path.exists():
            shutil.rmtree(path)
        writer = BagWriter(path, compression="none")
        keys: dict[tuple[str, str], int] = {}
        try:
            for when, topic, info, payload in sorted(self.entries, key=lambda e: e[0]):
                if info is None:
                    type_name, data = "std_msgs/msg/String", serialize(String(data=payload))
                else:
                    type_name = info.type_name
                    data = payload if isinstance(payload, bytes) else serialize(payload)
                key = keys.get((topic, type_name))
                if key is None:
                    definition, type_hash = type_definition(type_name)
                    qos = [info.qos] if info is not None else []
                    key = keys[(topic, type_name)] = writer.add_topic(
                        topic, type_name, definition, qos_profiles=qos, type_hash=type_hash
                    )
                writer.write(key, data, when)
        finally:
            writer.close()
        return path
