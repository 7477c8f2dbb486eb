"""The errors of :mod:`aiorobo.tf`, named as tf2 names them and carrying tf2's messages.

::

    AioroboError
    └── TransformError            (tf2's TransformException)
        ├── LookupError           a frame is unknown, or the tree has a loop
        ├── ConnectivityError     the two frames are in different trees
        ├── ExtrapolationError    the time is outside the data that is stored
        ├── InvalidArgument       an empty frame id, a leading '/', NaN, a bad quaternion
        └── TransformTimeout      a waiting lookup ran out of time (also a TimeoutError)

tf2_ros's Python names (``LookupException``, ``ConnectivityException``,
``ExtrapolationException``, ``InvalidArgumentException``, ``TimeoutException``,
``TransformException``) are aliases of these classes.
"""

from __future__ import annotations

import builtins

from aiorobo._errors import AioroboError

__all__ = [
    "ConnectivityError",
    "ConnectivityException",
    "ExtrapolationError",
    "ExtrapolationException",
    "InvalidArgument",
    "InvalidArgumentException",
    "LookupError",
    "LookupException",
    "TimeoutException",
    "TransformError",
    "TransformException",
    "TransformTimeout",
]


class TransformError(AioroboError):
    """Base of every tf error (tf2's ``TransformException``)."""


class LookupError(TransformError):
    """A frame does not exist (tf2's ``LookupException``), or the tree contains a loop."""


class ConnectivityError(TransformError):
    """The frames are not part of the same tree (tf2's ``ConnectivityException``)."""


class ExtrapolationError(TransformError):
    """The lookup would need data outside the stored time range (tf2's
    ``ExtrapolationException``); the message says which time and which data."""


class InvalidArgument(TransformError, ValueError):
    """A frame id or a transform tf2 refuses (tf2's ``InvalidArgumentException``)."""


class TransformTimeout(TransformError, builtins.TimeoutError):
    """A waiting lookup did not complete in time; ``reason`` is the error of the last try."""

    def __init__(self, message: str, reason: TransformError | None = None) -> None:
        super().__init__(message)
        self.reason = reason


TransformException = TransformError
LookupException = LookupError
ConnectivityException = ConnectivityError
ExtrapolationException = ExtrapolationError
InvalidArgumentException = InvalidArgument
TimeoutException = TransformTimeout
