"""Hand-written Message subclasses used by the message-base tests (no codegen involved)."""

from __future__ import annotations

from typing import Annotated, ClassVar

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from aiorobo._message import Message
from aiorobo._message_fields import (
    Bool,
    Byte,
    Char,
    Float32,
    Float64,
    Int8,
    Str,
    UInt64,
    array_default,
    array_of,
    bounded_str,
)


class Point(Message):
    __ros_type__: ClassVar[str] = "test_msgs/msg/Point"
    x: Float64 = 0.0
    y: Float64 = 0.0
    z: Float64 = 0.0


class Holder(Message):
    __ros_type__: ClassVar[str] = "test_msgs/msg/Holder"
    point: Point = Field(default_factory=Point)
    label: Annotated[str, bounded_str(4)] = ""


class Everything(Message):
    __ros_type__: ClassVar[str] = "test_msgs/msg/Everything"
    flag: Bool = False
    b: Byte = b"\x00"
    c: Char = 0
    i8: Int8 = 0
    u64: UInt64 = 0
    f32: Float32 = 0.0
    text: Str = ""
    u8s: Annotated[NDArray[np.uint8], array_of("uint8")] = Field(
        default_factory=array_default("uint8")
    )
    fixed3: Annotated[NDArray[np.float32], array_of("float32", fixed=3)] = Field(
        default_factory=array_default("float32", fixed=3)
    )
    upto2: Annotated[NDArray[np.int16], array_of("int16", bound=2)] = Field(
        default_factory=array_default("int16")
    )
    bools: Annotated[NDArray[np.bool_], array_of("bool")] = Field(
        default_factory=array_default("bool")
    )
    names: list[Annotated[str, bounded_str(3)]] = Field(default_factory=list, max_length=2)
    points: list[Point] = Field(default_factory=list)
    holder: Holder = Field(default_factory=Holder)
