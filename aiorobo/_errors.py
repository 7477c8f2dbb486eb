"""The aiorobo exception tree: every error the framework raises is an :class:`AioroboError`."""

from __future__ import annotations

__all__ = [
    "Abort",
    "AioroboError",
    "Canceled",
    "ClosedError",
    "DecodeError",
    "GoalAborted",
    "GoalCanceled",
    "GoalRejected",
    "InterfaceError",
    "InvalidLifecycleTransition",
    "InvalidNameError",
    "LifecycleError",
    "LoopRunningError",
    "ParameterError",
    "QoSError",
    "SealedMessageError",
    "ServiceError",
    "ServiceTimeout",
    "ServiceUnavailable",
    "TransitionFailed",
    "TransitionInProgress",
    "TransportError",
    "WouldBlock",
]


class AioroboError(Exception):
    """Root of every error raised by aiorobo."""


class InterfaceError(AioroboError, ValueError):
    """A .msg/.srv/.action text (or a type name) is invalid.

    ``path``, ``line`` and ``column`` locate the problem when it comes from a file.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.reason = message
        self.path = path
        self.line = line
        self.column = column
        where = path or "<string>"
        if line is not None:
            where += f":{line}"
            if column is not None:
                where += f":{column}"
        super().__init__(f"{where}: {message}" if (path or line is not None) else message)


class DecodeError(AioroboError, ValueError):
    """Bytes could not be decoded as the expected message type.

    ``field_path`` names the field being decoded (``"header.frame_id"``), when known.
    """

    def __init__(self, message: str, *, field_path: str = "", offset: int | None = None) -> None:
        self.reason = message
        self.field_path = field_path
        self.offset = offset
        where = f" at field {field_path!r}" if field_path else ""
        at = f" (byte offset {offset})" if offset is not None else ""
        super().__init__(f"cannot decode{where}{at}: {message}")


class SealedMessageError(AioroboError, AttributeError):
    """A published (sealed, read-only) message was mutated."""


class InvalidNameError(AioroboError, ValueError):
    """A node, namespace, topic or service name is not valid by ROS 2's rules."""


class QoSError(AioroboError, ValueError):
    """A QoS profile is invalid, or an operation is not allowed under it."""


class WouldBlock(QoSError):
    """A non-blocking operation (``publish_nowait`` under KEEP_ALL) found no room."""


class ParameterError(AioroboError, ValueError):
    """A parameter could not be declared, read or set; ``reason`` says why."""


class TransportError(AioroboError):
    """The transport failed (a session could not be opened, a router is unreachable...)."""


class ClosedError(AioroboError):
    """The node, endpoint or context was already closed."""


class ServiceTimeout(AioroboError, TimeoutError):
    """A service call (or a wait for a service) did not finish within its timeout."""


class ServiceUnavailable(AioroboError):
    """No server answers: none exists, or the server went away during the call."""


class ServiceError(AioroboError):
    """The remote handler raised; ``error_type`` and ``error_message`` say what it raised."""

    def __init__(self, error_type: str, error_message: str, *, service: str = "") -> None:
        self.error_type = error_type
        self.error_message = error_message
        self.service = service
        where = f" in service {service}" if service else ""
        super().__init__(f"remote handler{where} raised {error_type}: {error_message}")


class GoalRejected(AioroboError):
    """The action server rejected the goal; ``reason`` is what its ``accept=`` said, when the
    server runs in this process (ROS 2's reply carries no reason across processes)."""

    def __init__(self, message: str = "goal rejected", *, reason: str | None = None) -> None:
        self.reason = reason
        super().__init__(message)


class GoalAborted(AioroboError):
    """The action goal ended ABORTED; ``result`` holds the result the server sent."""

    def __init__(self, message: str = "goal aborted", result: object | None = None) -> None:
        self.result = result
        super().__init__(message)


class GoalCanceled(AioroboError):
    """The action goal ended CANCELED; ``result`` holds the (partial) result."""

    def __init__(self, message: str = "goal canceled", result: object | None = None) -> None:
        self.result = result
        super().__init__(message)


class Abort(AioroboError):
    """Raised inside an action ``execute`` to end the goal ABORTED with ``result``."""

    def __init__(self, result: object | None = None) -> None:
        self.result = result
        super().__init__("goal aborted by the server")


class Canceled(AioroboError):
    """Raised inside an action ``execute`` to end the goal CANCELED with a partial ``result``."""

    def __init__(self, result: object | None = None) -> None:
        self.result = result
        super().__init__("goal canceled by the server")


class LoopRunningError(AioroboError, RuntimeError):
    """:func:`aiorobo.run` was called where an event loop already runs (a Jupyter cell, an
    ``async def``, or a module imported by ``aiorobo run``)."""


class LifecycleError(AioroboError):
    """A managed (lifecycle) node could not take a transition; the subclasses say why."""


class TransitionFailed(LifecycleError):
    """A lifecycle transition did not succeed.

    Raised inside a hook (``raise aiorobo.TransitionFailed("no camera")``) to fail the
    transition: the node goes back to the primary state it came from. Raised to the caller of a
    transition that failed or ended in ErrorProcessing; ``reason`` says why (when known),
    ``state`` is the label of the state the node ended in, ``node`` the node's name.
    """

    def __init__(self, reason: str = "", *, state: str = "", node: str = "") -> None:
        self.reason = reason
        self.state = state
        self.node = node
        parts = [f"node {node}: " if node else "", reason or "transition failed"]
        if state:
            parts.append(f" (now {state})")
        super().__init__("".join(parts))


class InvalidLifecycleTransition(LifecycleError, ValueError):
    """A transition that is unknown, or not valid from the node's current state.

    ``state`` is the current state's label, ``transition`` what was asked for, ``valid`` the
    labels of the transitions that are valid now.
    """

    def __init__(
        self, state: str, transition: object, valid: tuple[str, ...], *, node: str = ""
    ) -> None:
        self.state = state
        self.transition = transition
        self.valid = valid
        who = f"node {node} in" if node else "in"
        allowed = ", ".join(valid) if valid else "none"
        super().__init__(
            f"{who} state {state} cannot take transition {transition!r} (valid now: {allowed})"
        )


class TransitionInProgress(LifecycleError):
    """A transition was asked for while another one is still running (as in rclcpp)."""
