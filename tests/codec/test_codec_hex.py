"""Byte-exact CDR against the hex examples of research/interfaces_cdr_rihs.md (section 2)."""

from __future__ import annotations

import numpy as np
import pytest

from aiorobo.codec import deserialize, serialize
from tests.codec.codec_helpers import adhoc_class, message_class, same_message

LE = "00 01 00 00"


def _hex(data: bytes) -> str:
    return data.hex(" ")


def _check(msg: object, body_hex: str) -> None:
    expected = bytes.fromhex(LE + " " + body_hex)
    data = serialize(msg)
    assert _hex(data) == _hex(expected)
    assert same_message(deserialize(data, type(msg)), msg)


@pytest.mark.parametrize(
    ("text", "body"),
    [
        ("hi", "03 00 00 00 68 69 00"),
        ("", "01 00 00 00 00"),
        ("é", "03 00 00 00 c3 a9 00"),
    ],
)
def test_string(text: str, body: str) -> None:
    _check(message_class("std_msgs/msg/String")(data=text), body)


def test_empty_message_is_one_dummy_byte() -> None:
    _check(message_class("std_msgs/msg/Empty")(), "00")


def test_float64_at_offset_zero() -> None:
    _check(message_class("std_msgs/msg/Float64")(data=1.0), "00 00 00 00 00 00 f0 3f")


def test_point() -> None:
    msg = message_class("geometry_msgs/msg/Point")(x=1.0, y=2.0, z=3.0)
    body = "00 00 00 00 00 00 f0 3f 00 00 00 00 00 00 00 40 00 00 00 00 00 00 08 40"
    _check(msg, body)
    assert len(serialize(msg)) == 28


def test_header() -> None:
    time = message_class("builtin_interfaces/msg/Time")(sec=1, nanosec=2)
    msg = message_class("std_msgs/msg/Header")(stamp=time, frame_id="map")
    _check(msg, "01 00 00 00 02 00 00 00 04 00 00 00 6d 61 70 00")


def test_uint8_then_float64_pads_seven() -> None:
    body = "01 00 00 00 00 00 00 00 00 00 00 00 00 00 f0 3f"
    _check(adhoc_class("uint8 a\nfloat64 b")(a=1, b=1.0), body)


def test_nested_struct_is_not_aligned_itself() -> None:
    point = message_class("geometry_msgs/msg/Point")(x=1.0, y=0.0, z=0.0)
    msg = adhoc_class("uint8 a\ngeometry_msgs/Point p")(a=1, p=point)
    data = serialize(msg)
    assert data[4:12] == bytes.fromhex("01 00 00 00 00 00 00 00")
    assert data[12:20] == bytes.fromhex("00 00 00 00 00 00 f0 3f")
    assert same_message(deserialize(data, type(msg)), msg)


def test_string_then_uint64() -> None:
    msg = adhoc_class("string s\nuint64 v")(s="ab", v=1)
    _check(msg, "03 00 00 00 61 62 00 00 01 00 00 00 00 00 00 00")


def test_empty_sequence_has_no_element_alignment() -> None:
    msg = adhoc_class("float64[] a\nuint8 b")(a=np.zeros(0), b=7)
    _check(msg, "00 00 00 00 07")


def test_string_sequence() -> None:
    msg = adhoc_class("uint8 a\nstring[] n\nint16 x")(a=9, n=["x", "yz"], x=-1)
    _check(msg, "09 00 00 00 02 00 00 00 02 00 00 00 78 00 00 00 03 00 00 00 79 7a 00 00 ff ff")


def test_fixed_array_has_no_count() -> None:
    msg = adhoc_class("bool[3] f\nint32 v")(f=[True, False, True], v=5)
    _check(msg, "01 00 01 00 05 00 00 00")


def test_bounded_string_and_sequence() -> None:
    msg = adhoc_class("string<=5 s\nint32[<=3] v")(s="abc", v=[1, 2])
    _check(msg, "04 00 00 00 61 62 63 00 02 00 00 00 01 00 00 00 02 00 00 00")


def test_empty_nested_message_inline() -> None:
    empty = message_class("std_msgs/msg/Empty")()
    msg = adhoc_class("uint8 a\nstd_msgs/Empty e\nuint8 b")(a=1, e=empty, b=2)
    _check(msg, "01 00 02")


def test_fibonacci_send_goal_request() -> None:
    uuid_cls = message_class("unique_identifier_msgs/msg/UUID")
    goal_cls = message_class("example_interfaces/action/Fibonacci_Goal")
    req_cls = message_class("example_interfaces/action/Fibonacci_SendGoal_Request")
    uuid = np.arange(16, dtype=np.uint8)
    msg = req_cls(goal_id=uuid_cls(uuid=uuid), goal=goal_cls(order=5))
    _check(msg, _hex(uuid.tobytes()) + " 05 00 00 00")


def test_fibonacci_send_goal_response() -> None:
    time = message_class("builtin_interfaces/msg/Time")(sec=10, nanosec=20)
    resp = message_class("example_interfaces/action/Fibonacci_SendGoal_Response")
    _check(resp(accepted=True, stamp=time), "01 00 00 00 0a 00 00 00 14 00 00 00")


def test_wstring_units_are_uint32() -> None:
    _check(
        message_class("example_interfaces/msg/WString")(data="hi"),
        "02 00 00 00 68 00 00 00 69 00 00 00",
    )


def test_wstring_surrogate_pair_counts_two_units() -> None:
    msg = message_class("example_interfaces/msg/WString")(data="\U0001f600")
    _check(msg, "02 00 00 00 3d d8 00 00 00 de 00 00")


def test_big_endian_input() -> None:
    cls = adhoc_class("uint8 a\nstring s\nfloat64[] d\nint16[2] w")
    data = bytes.fromhex(
        "00 00 00 00 07 00 00 00 00 00 00 03 61 62 00 00 00 00 00 02"
        " 3f f0 00 00 00 00 00 00 40 00 00 00 00 00 00 00 ff fe 00 05"
    )
    msg = deserialize(data, cls)  # type: ignore[var-annotated]
    assert msg.a == 7 and msg.s == "ab"
    assert msg.d.tolist() == [1.0, 2.0] and msg.d.dtype == np.dtype("<f8")
    assert msg.w.tolist() == [-2, 5]
    assert serialize(msg)[:4] == bytes.fromhex(LE)


def test_trailing_padding_up_to_three_bytes() -> None:
    cls = message_class("std_msgs/msg/String")
    data = serialize(cls(data="hi"))
    for extra in range(4):
        assert deserialize(data + bytes(extra), cls).data == "hi"
    assert deserialize(bytes.fromhex("00 01 00 01") + data[4:] + b"\0", cls).data == "hi"
