"""``/rosout`` and the logger-level services of a node.

While a node runs, a :class:`RosoutHandler` on ``node.logger`` publishes every record it
passes as ``rcl_interfaces/msg/Log`` on ``/rosout`` (KEEP_LAST 1000, transient local, 10 s
lifespan, as rcl does). ``<node>/get_logger_levels`` and ``<node>/set_logger_levels`` read and
set stdlib logging levels (ROS levels DEBUG=10, INFO=20, WARN=30, ERROR=40, FATAL=50 are
stdlib's DEBUG, INFO, WARNING, ERROR, CRITICAL; 0 is unset).
"""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING, Any

from aiorobo.qos import Durability, QoS

if TYPE_CHECKING:
    from aiorobo._publisher import Publisher
    from aiorobo._supervisor import Supervisor

__all__ = ["ROSOUT_QOS", "RosoutHandler", "ros_level", "start_rosout"]

NS = 1_000_000_000
#: The QoS rcl gives ``/rosout``.
ROSOUT_QOS = QoS(depth=1000, durability=Durability.TRANSIENT_LOCAL, lifespan=10.0)
_ROS_LEVELS = (0, 10, 20, 30, 40, 50)
_LEVEL_NAMES = "0 (unset), 10 (DEBUG), 20 (INFO), 30 (WARN), 40 (ERROR), 50 (FATAL)"


def ros_level(level: int) -> int:
    """The ROS severity (10..50) of a stdlib logging level."""
    for ros in (10, 20, 30, 40):
        if level <= ros:
            return ros
    return 50


class RosoutHandler(logging.Handler):
    """Publishes log records as ``rcl_interfaces/msg/Log`` on the node's ``/rosout``.

    Records from other threads than the event loop's are not published (counted in
    :attr:`dropped`), nor records logged while publishing one.
    """

    def __init__(self, publisher: Publisher[Any]) -> None:
        super().__init__()
        self.publisher = publisher
        self.dropped = 0
        self._thread = threading.get_ident()
        self._busy = False
        from aiorobo._msgs.rcl_interfaces.msg import Log

        self._log_type = Log

    def emit(self, record: logging.LogRecord) -> None:
        if self._busy or threading.get_ident() != self._thread or self.publisher.closed:
            self.dropped += 1
            return
        self._busy = True
        try:
            from aiorobo._msgs.builtin_interfaces.msg import Time

            sec, nanosec = divmod(int(record.created * NS), NS)
            msg = self._log_type(
                stamp=Time(sec=sec, nanosec=nanosec),
                level=ros_level(record.levelno),
                name=record.name,
                msg=record.getMessage(),
                file=record.pathname,
                function=record.funcName or "",
                line=max(0, record.lineno or 0),
            )
            self.publisher.publish_nowait(msg)
        except Exception:
            self.dropped += 1
        finally:
            self._busy = False


def start_rosout(node: Supervisor) -> None:
    """Publish the node's logger on ``/rosout`` while the node runs, and serve its
    logger-level services."""
    from aiorobo._msgs.rcl_interfaces.msg import Log

    logger = node.logger
    publisher = node.create_publisher(Log, "/rosout", ROSOUT_QOS)
    handler = RosoutHandler(publisher)
    publisher.add_close_callback(lambda: logger.removeHandler(handler))
    if logger.level == logging.NOTSET:
        logger.setLevel(logging.INFO)  # ROS's default severity
    logger.addHandler(handler)
    _serve_logger_levels(node)


def _serve_logger_levels(node: Supervisor) -> None:
    from aiorobo._msgs.rcl_interfaces.msg import LoggerLevel, SetLoggerLevelsResult
    from aiorobo._msgs.rcl_interfaces.srv import GetLoggerLevels, SetLoggerLevels

    def get_levels(request: Any) -> Any:
        levels = [
            LoggerLevel(name=name, level=logging.getLogger(name).level) for name in request.names
        ]
        return GetLoggerLevels.Response(levels=levels)

    def set_levels(request: Any) -> Any:
        results = []
        for entry in request.levels:
            if entry.level not in _ROS_LEVELS:
                results.append(
                    SetLoggerLevelsResult(
                        successful=False,
                        reason=f"level {entry.level} is not one of {_LEVEL_NAMES}",
                    )
                )
                continue
            logging.getLogger(entry.name).setLevel(int(entry.level))
            results.append(SetLoggerLevelsResult(successful=True))
        return SetLoggerLevels.Response(results=results)

    qos = QoS.services_default()
    node.create_service(GetLoggerLevels, f"{node.fqn}/get_logger_levels", get_levels, qos=qos)
    node.create_service(SetLoggerLevels, f"{node.fqn}/set_logger_levels", set_levels, qos=qos)
