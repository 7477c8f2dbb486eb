"""Bad bytes raise DecodeError with the field path; invalid messages raise EncodeError; fuzzing."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aiorobo import DecodeError
from aiorobo.codec import EncodeError, deserialize, serialize
from aiorobo.codec._api import _plan
from aiorobo.codec._checked import CheckedReader
from tests.codec.codec_helpers import adhoc_class, message_class, same_message
from tests.codec.codec_strategies import messages

String = message_class("std_msgs/msg/String")
Header = message_class("std_msgs/msg/Header")
LE = bytes.fromhex("00 01 00 00")


def _decode_error(data: bytes, cls: type) -> DecodeError:
    with pytest.raises(DecodeError) as info:
        deserialize(data, cls)
    return info.value


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"", "shorter than the 4-byte CDR header"),
        (b"\x00\x01", "shorter than the 4-byte CDR header"),
        (bytes.fromhex("00 07 00 00 01 00 00 00 00"), "unsupported encapsulation 00 07"),
        (bytes.fromhex("01 01 00 00 01 00 00 00 00"), "unsupported encapsulation 01 01"),
        (bytes.fromhex("00 01 01 00 01 00 00 00 00"), "unsupported encapsulation options"),
        (bytes.fromhex("00 01 00 04 01 00 00 00 00"), "unsupported encapsulation options"),
    ],
)
def test_bad_header(data: bytes, reason: str) -> None:
    assert reason in str(_decode_error(data, String))


def test_truncated_string_names_the_field() -> None:
    data = serialize(Header(frame_id="map"))
    for cut in range(4, len(data)):
        err = _decode_error(data[:cut], Header)
        assert err.field_path in ("stamp.sec", "stamp.nanosec", "frame_id"), cut


def test_length_past_the_end() -> None:
    err = _decode_error(LE + bytes.fromhex("ff ff ff 7f 61 00"), String)
    assert err.field_path == "data" and err.offset is not None


def test_missing_nul_and_invalid_utf8() -> None:
    assert "NUL" in str(_decode_error(LE + bytes.fromhex("02 00 00 00 61 62"), String))
    err = _decode_error(LE + bytes.fromhex("03 00 00 00 c3 28 00"), String)
    assert "UTF-8" in str(err) and err.field_path == "data"


def test_invalid_utf16_wstring() -> None:
    cls = message_class("example_interfaces/msg/WString")
    lone = LE + bytes.fromhex("01 00 00 00 00 d8 00 00")
    assert "UTF-16" in str(_decode_error(lone, cls))
    big = LE + bytes.fromhex("01 00 00 00 00 00 01 00")
    assert "0xFFFF" in str(_decode_error(big, cls))


def test_bool_must_be_zero_or_one() -> None:
    cls = message_class("std_msgs/msg/Bool")
    assert deserialize(LE + b"\x01", cls).data is True
    err = _decode_error(LE + b"\x02", cls)
    assert err.field_path == "data" and "not 0 or 1" in str(err)
    arrays = adhoc_class("bool[] flags")
    err = _decode_error(LE + bytes.fromhex("03 00 00 00 01 00 05"), arrays)
    assert err.field_path == "flags[2]"


def test_bounds_are_enforced_on_input() -> None:
    cls = adhoc_class("string<=2 s\nint32[<=1] v")
    good = serialize(cls(s="ab", v=[1]))
    assert same_message(deserialize(good, cls), cls(s="ab", v=[1]))
    long_string = LE + bytes.fromhex("04 00 00 00 61 62 63 00 00 00 00 00")
    assert _decode_error(long_string, cls).field_path == "s"
    long_array = LE + bytes.fromhex("01 00 00 00 00 00 00 00 02 00 00 00 01 00 00 00 02 00 00 00")
    assert _decode_error(long_array, cls).field_path == "v"


def test_too_many_trailing_bytes() -> None:
    data = serialize(String(data="hi"))
    assert "unexpected bytes" in str(_decode_error(data + bytes(4), String))


def test_forged_count_of_nested_sequence_fails_fast() -> None:
    cls = message_class("visualization_msgs/msg/MarkerArray")
    err = _decode_error(LE + bytes.fromhex("ff ff ff ff 00 00 00 00"), cls)
    assert err.field_path == "markers" and "past the end" in str(err)
    cls = message_class("sensor_msgs/msg/JointState")
    forged = bytearray(serialize(cls()))
    forged[20:24] = b"\xff\xff\xff\xff"  # the count of `name`
    assert _decode_error(bytes(forged), cls).field_path == "name"


def test_nested_path_in_sequences() -> None:
    cls = message_class("diagnostic_msgs/msg/DiagnosticArray")
    status = message_class("diagnostic_msgs/msg/DiagnosticStatus")
    data = serialize(cls(status=[status(name="a"), status(name="b", hardware_id="hw")]))
    err = _decode_error(data[:-3], cls)
    assert err.field_path.startswith("status[1].")


def test_empty_message_needs_its_dummy_byte() -> None:
    cls = adhoc_class("uint8 a\nstd_msgs/Empty e")
    assert _decode_error(LE + b"\x01", cls).field_path == "e"


# -- serializing invalid messages (validation bypassed) ------------------------------------------


def _bypass(cls: Any, **values: Any) -> Any:
    msg = cls()
    msg.__dict__.update(values)
    return msg


@pytest.mark.parametrize(
    ("text", "values", "path"),
    [
        ("int32[<=2] v", {"v": np.arange(3, dtype=np.int32)}, "v"),
        ("float64[3] v", {"v": np.zeros(2)}, "v"),
        ("string<=2 s", {"s": "abc"}, "s"),
        ("string[<=1] s", {"s": ["a", "b"]}, "s"),
        ("uint8 a", {"a": 256}, "a"),
        ("int8 a", {"a": "x"}, "a"),
        ("string s", {"s": b"bytes"}, "s"),
        ("string s", {"s": "\udc80"}, "s"),
        ("uint8[] a", {"a": [1, 300]}, "a"),
        ("float32 f", {"f": 1e300}, "f"),
        ("geometry_msgs/Point p", {"p": "nope"}, "p"),
        ("uint8[] a", {"a": np.zeros((2, 2), np.uint8)}, "a"),
    ],
)
def test_invalid_message_raises_encode_error(text: str, values: dict[str, Any], path: str) -> None:
    cls = adhoc_class(text)
    with pytest.raises(EncodeError) as info:
        serialize(_bypass(cls, **values))
    assert info.value.field_path == path


def test_lenient_values_take_the_checked_path() -> None:
    cls = adhoc_class("float32[] f\nbyte b\nuint8[2] u")
    msg = _bypass(cls, f=[1.0, 2.0], b=7, u=b"\x01\x02")
    expected = LE + bytes.fromhex("02 00 00 00 00 00 80 3f 00 00 00 40 07 01 02")
    assert serialize(msg) == expected
    strided = _bypass(cls, f=np.arange(6, dtype=np.float32)[::3], b=b"\x07", u=np.ones(2, np.uint8))
    assert serialize(strided)[4:16] == bytes.fromhex("02 00 00 00 00 00 00 00 00 00 40 40")


# -- fuzzing ---------------------------------------------------------------------------------

FUZZ_TYPES = [
    "std_msgs/msg/String",
    "std_msgs/msg/Header",
    "geometry_msgs/msg/PoseStamped",
    "sensor_msgs/msg/LaserScan",
    "sensor_msgs/msg/Image",
    "sensor_msgs/msg/PointCloud2",
    "sensor_msgs/msg/JointState",
    "tf2_msgs/msg/TFMessage",
    "action_msgs/msg/GoalStatusArray",
    "diagnostic_msgs/msg/DiagnosticArray",
    "visualization_msgs/msg/MarkerArray",
    "example_interfaces/msg/WString",
    "std_msgs/msg/Empty",
    "std_msgs/msg/Bool",
    "rcl_interfaces/msg/ParameterEvent",
    "sensor_msgs/msg/CameraInfo",
]


def _fast_and_checked_agree(data: bytes, cls: type) -> None:
    """deserialize raises only DecodeError, and the checking reader agrees with the fast path."""
    try:
        fast = deserialize(data, cls)  # type: ignore[var-annotated]
    except DecodeError:
        fast = None
    if len(data) < 4 or data[:2] not in (b"\x00\x00", b"\x00\x01") or data[2] or data[3] > 3:
        assert fast is None
        return
    reader = CheckedReader(data, little=data[1] == 1)
    try:
        checked = reader.message(_plan(cls))
        reader.finish()
    except DecodeError:
        checked = None
    assert (fast is None) == (checked is None)
    if fast is not None:
        assert same_message(fast, checked)


_FUZZ = settings(
    max_examples=int(os.environ.get("AIOROBO_CODEC_FUZZ_EXAMPLES", "300")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@_FUZZ
@given(name=st.sampled_from(FUZZ_TYPES), body=st.binary(max_size=64), little=st.booleans())
def test_fuzz_random_bytes(name: str, body: bytes, little: bool) -> None:
    head = LE if little else bytes(4)
    _fast_and_checked_agree(head + body, message_class(name))


@_FUZZ
@given(data=st.data())
def test_fuzz_mutated_samples(data: st.DataObject) -> None:
    cls = message_class(data.draw(st.sampled_from(FUZZ_TYPES)))
    sample = bytearray(serialize(data.draw(messages(cls))))
    for _ in range(data.draw(st.integers(1, 4))):
        action = data.draw(st.sampled_from(["flip", "cut", "extend", "set"]))
        at = data.draw(st.integers(0, max(len(sample) - 1, 0)))
        if action == "flip" and sample:
            sample[at] ^= 1 << data.draw(st.integers(0, 7))
        elif action == "cut":
            del sample[at:]
        elif action == "extend":
            sample += data.draw(st.binary(min_size=1, max_size=8))
        elif sample:
            sample[at] = data.draw(st.sampled_from([0, 1, 2, 0x7F, 0x80, 0xFF]))
    _fast_and_checked_agree(bytes(sample), cls)


def test_deserializer_gives_what_deserialize_gives() -> None:
    """``deserializer(cls)`` (a bag reader's per-topic function): the same messages for
    bytes, bytearray, memoryview and big-endian input, and the same DecodeError."""
    from aiorobo.codec import deserializer

    cls = message_class("geometry_msgs/msg/PoseStamped")
    msg = cls()
    msg.header.frame_id, msg.pose.position.x = "map", 1.25
    data = serialize(msg)
    decode: Any = deserializer(cls)
    for wrapped in (data, bytearray(data), memoryview(data)):
        assert decode(wrapped) == deserialize(wrapped, cls) == msg
    broken = data[:-9]
    with pytest.raises(DecodeError) as expected:
        deserialize(broken, cls)
    with pytest.raises(DecodeError) as got:
        decode(broken)
    assert str(got.value) == str(expected.value)
    big_cls = adhoc_class("uint8 a\nstring s")
    big = bytes.fromhex("00 00 00 00 07 00 00 00 00 00 00 03 61 62 00")
    assert deserializer(big_cls)(big) == deserialize(big, big_cls)
    assert deserializer(big_cls)(big).s == "ab"
