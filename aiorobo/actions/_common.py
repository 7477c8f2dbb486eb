"""What action servers and clients share: endpoint names, QoS, goal ids and goal policies."""

from __future__ import annotations

import enum
from collections import OrderedDict
from typing import Any

from aiorobo.qos import Durability, QoS

__all__ = [
    "FEEDBACK_QOS",
    "STATUS_QOS",
    "GoalPolicy",
    "action_endpoints",
    "goal_id_text",
    "note_rejection",
    "rejection_reason",
]

#: rcl_action's status topic profile: reliable, transient local, KEEP_LAST 1 (the latest array)
STATUS_QOS = QoS(depth=1, durability=Durability.TRANSIENT_LOCAL)
#: rcl_action's feedback topic profile (the default profile); clients keep more per goal
FEEDBACK_QOS = QoS(depth=10)
#: requests of the goal and result services handled at once (workers start lazily)
SERVICE_CONCURRENCY = 1 << 16


class GoalPolicy(enum.Enum):
    """What an action server does with a new goal while others are active.

    - ``PARALLEL``: run every accepted goal at once (rclpy's default);
    - ``QUEUE``: accept it and run goals one at a time, in the order they came;
    - ``REJECT_WHILE_BUSY``: reject it while a goal is active;
    - ``PREEMPT``: accept it, cancel the active goals, and run it once they have ended.
    """

    PARALLEL = "parallel"
    QUEUE = "queue"
    REJECT_WHILE_BUSY = "reject_while_busy"
    PREEMPT = "preempt"

    @classmethod
    def of(cls, value: GoalPolicy | str) -> GoalPolicy:
        """The policy named ``value`` (an enum member or its string value)."""
        try:
            return cls(value)
        except ValueError:
            names = ", ".join(repr(p.value) for p in cls)
            raise ValueError(f"unknown goal policy {value!r}: choose one of {names}") from None


def action_endpoints(action: str) -> dict[str, str]:
    """rcl_action's service and topic names under a fully qualified action name."""
    prefix = f"{action}/_action"
    return {
        "send_goal": f"{prefix}/send_goal",
        "cancel_goal": f"{prefix}/cancel_goal",
        "get_result": f"{prefix}/get_result",
        "feedback": f"{prefix}/feedback",
        "status": f"{prefix}/status",
    }


def goal_id_bytes(uuid_msg: Any) -> bytes:
    """The 16 bytes of a ``unique_identifier_msgs/msg/UUID``."""
    return bytes(uuid_msg.uuid)


def goal_id_text(goal_id: bytes) -> str:
    """A goal id in the usual 8-4-4-4-12 hex form."""
    h = goal_id.hex()
    return f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:]}"


def time_ns(stamp: Any) -> int:
    """Nanoseconds of a ``builtin_interfaces/msg/Time``."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def time_msg(ns: int) -> Any:
    """A ``builtin_interfaces/msg/Time`` for ``ns`` nanoseconds."""
    from aiorobo._msgs.builtin_interfaces.msg import Time

    sec, nanosec = divmod(ns, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


#: ROS 2's SendGoal reply carries no reason: servers in this process note theirs here, by goal
#: id, so that a client of this process can give it (bounded; the oldest are forgotten)
_REJECTIONS: OrderedDict[bytes, str] = OrderedDict()
_REJECTIONS_KEPT = 256


def note_rejection(goal_id: bytes, reason: str) -> None:
    """Remember why the goal ``goal_id`` was rejected (for clients in this process)."""
    _REJECTIONS[goal_id] = reason
    while len(_REJECTIONS) > _REJECTIONS_KEPT:
        _REJECTIONS.popitem(last=False)


def rejection_reason(goal_id: bytes) -> str | None:
    """Why a server of this process rejected ``goal_id``; None when it is not known (the
    server runs in another process: ROS 2's reply carries no reason)."""
    return _REJECTIONS.pop(goal_id, None)
