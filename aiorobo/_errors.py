"""Every public exception of aiorobo, in one tree rooted at :class:`AioroboError`.

::

    AioroboError
    ├── InterfaceError (ValueError)        a .msg/.srv/.action text or type name is invalid
    ├── DecodeError (ValueError)           bytes are not a valid message of the type
    ├── EncodeError (ValueError)           a message cannot be written as CDR
    ├── SealedMessageError (AttributeError) a published (read-only) message was mutated
    ├── InvalidNameError (ValueError)      a name breaks ROS 2's rules
    ├── QoSError (ValueError)              an invalid profile, or not allowed under it
    │   └── WouldBlock                     a non-blocking call found no room / no message
    ├── ParameterError (ValueError)        a parameter cannot be declared, read or set
    ├── ArgumentError (ValueError)         a ROS command-line argument is malformed
    ├── TransportError                     the transport failed
    ├── ClosedError                        the node, endpoint or context is closed
    ├── NotStartedError                    the node has not started yet
    ├── LoopRunningError (RuntimeError)    aiorobo.run() called where a loop already runs
    ├── WaitTimeout (TimeoutError)         a wait ran out (aiorobo.blocking)
    │   └── ServiceTimeout                 a service call did not finish in time
    ├── ServiceUnavailable                 no server answers
    ├── ServiceError                       the remote service handler raised
    ├── GoalRejected                       the action server rejected the goal
    ├── GoalAborted                        the goal ended ABORTED (``result``)
    ├── GoalCanceled                       the goal ended CANCELED (``result``)
    ├── InvalidTransition (ValueError)     an event the goal state machine does not allow
    ├── Abort                              raised in an action's execute: end ABORTED
    ├── Canceled                           raised in an action's execute: end CANCELED
    ├── BagError                           a bag cannot be written, opened or read
    ├── LifecycleError                     a managed node could not take a transition
    │   ├── TransitionFailed               a transition did not succeed (or raise it in a hook)
    │   ├── InvalidLifecycleTransition (ValueError) not valid from the current state
    │   └── TransitionInProgress           another transition is still running
    └── ToolError                          errors of the command-line tools only
        ├── CliError                       a command fails (one line, exit code 2)
        ├── CliTimeout                     a command's --timeout ran out (exit code 1)
        ├── TargetError (ValueError)       a ``module:node`` target gives no nodes
        ├── LaunchError (ValueError)       a launch file is malformed
        ├── MessageInputError (ValueError) text does not fit a message type
        └── GraphvizMissing                SVG/PNG output needs Graphviz's ``dot``

The modules that raise them re-export them under their old names (``aiorobo.codec.
EncodeError``, ``aiorobo.bag.BagError``, ``aiorobo.args.ArgumentError`` ...).
"""

from __future__ import annotations

import enum
from collections.abc import Sequence

__all__ = [
    "Abort",
    "AioroboError",
    "ArgumentError",
    "BagError",
    "Canceled",
    "CliError",
    "CliTimeout",
    "ClosedError",
    "DecodeError",
    "EncodeError",
    "GoalAborted",
    "GoalCanceled",
    "GoalRejected",
    "GraphvizMissing",
    "InterfaceError",
    "InvalidLifecycleTransition",
    "InvalidNameError",
    "InvalidTransition",
    "LaunchError",
    "LifecycleError",
    "LoopRunningError",
    "MessageInputError",
    "NotStartedError",
    "ParameterError",
    "QoSError",
    "SealedMessageError",
    "ServiceError",
    "ServiceTimeout",
    "ServiceUnavailable",
    "TargetError",
    "ToolError",
    "TransitionFailed",
    "TransitionInProgress",
    "TransportError",
    "WaitTimeout",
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


class EncodeError(AioroboError, ValueError):
    """A message holds a value that cannot be written as CDR (wrong type, out of range, too long).

    Validation on construction normally prevents this; it happens when validation was bypassed.
    ``field_path`` names the field (``"points[3].x"``).
    """

    def __init__(self, message: str, *, field_path: str = "") -> None:
        self.reason = message
        self.field_path = field_path
        where = f" field {field_path!r}" if field_path else ""
        super().__init__(f"cannot serialize{where}: {message}")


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
    """A non-blocking operation found no room (``publish_nowait`` under KEEP_ALL) or nothing
    to take (``receive_nowait``)."""


class ParameterError(AioroboError, ValueError):
    """A parameter could not be declared, read or set; ``reason`` says why."""


class ArgumentError(AioroboError, ValueError):
    """A ROS command-line argument is malformed or unknown."""


class TransportError(AioroboError):
    """The transport failed (a session could not be opened, a router is unreachable...)."""


class ClosedError(AioroboError):
    """The node, endpoint or context was already closed."""


class NotStartedError(AioroboError):
    """The node has not started yet (an endpoint created before it starts works once it
    runs)."""


class WaitTimeout(AioroboError, TimeoutError):
    """A wait did not finish within its timeout (a message, feedback or a result in
    :mod:`aiorobo.blocking`)."""


class ServiceTimeout(WaitTimeout):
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


class InvalidTransition(AioroboError, ValueError):
    """An event that the goal state machine does not allow in the goal's current state;
    ``state`` and ``event`` say which, ``allowed`` names the events it would take."""

    def __init__(
        self, state: enum.Enum, event: enum.Enum, goal: str = "", allowed: Sequence[str] = ()
    ) -> None:
        self.state = state
        self.event = event
        self.allowed = tuple(allowed)
        which = f"goal {goal} " if goal else "a goal "
        hint = f"allowed: {', '.join(allowed)}" if allowed else "it has ended; nothing is allowed"
        super().__init__(f"{which}in state {state.name} cannot take event {event.name} ({hint})")


class BagError(AioroboError):
    """A bag cannot be written, opened or read (the message says why and what to do)."""


class ToolError(AioroboError):
    """Root of the errors only the command-line tools raise."""


class CliError(ToolError):
    """An error a command reports as one line, exiting with code 2."""


class CliTimeout(ToolError):
    """A wait ran out (``--timeout``): one line, exit code 1."""


class TargetError(ToolError, ValueError):
    """A ``module:node`` target cannot be found or does not give nodes."""


class LaunchError(ToolError, ValueError):
    """A launch file is malformed; the message names the entry and the key."""


class MessageInputError(ToolError, ValueError):
    """Text given for a message does not fit its type; ``field`` and ``reason`` say why."""

    def __init__(self, type_name: str, field: str, reason: str) -> None:
        self.type_name = type_name
        self.field = field
        self.reason = reason
        where = f"field {field!r}" if field else "the message"
        super().__init__(f"{type_name}: {where}: {reason}")


class GraphvizMissing(ToolError):
    """SVG/PNG output needs Graphviz's ``dot`` binary, which is not installed."""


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
