"""Small message types for core tests that must not depend on the generated interfaces."""

from __future__ import annotations

from typing import ClassVar

from aiorobo._message import Message


class Text(Message):
    """A one-string message."""

    __ros_type__: ClassVar[str] = "aiorobo_test/msg/Text"
    __ros_hash__: ClassVar[str] = ""
    data: str = ""


class Count(Message):
    """A one-integer message."""

    __ros_type__: ClassVar[str] = "aiorobo_test/msg/Count"
    __ros_hash__: ClassVar[str] = ""
    n: int = 0
