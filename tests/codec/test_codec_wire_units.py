"""float32 NaN bits survive a scalar decode/encode; string bounds count what the wire counts."""

from __future__ import annotations

import struct

import pytest

import aiorobo
from aiorobo import DecodeError
from aiorobo.codec import EncodeError, deserialize, serialize
from interfaces.std_msgs.msg import Float32
from tests.codec.codec_helpers import adhoc_class

HEADER = bytes.fromhex("00010000")


@pytest.mark.parametrize("bits", [0x7F800001, 0xFF800001, 0x7FA00000, 0xFFC00123, 0x7FC00000])
def test_float32_nan_bits_survive_a_scalar_round_trip(bits: int) -> None:
    data = HEADER + struct.pack("<I", bits)
    for source in (data, bytearray(data), memoryview(data)):
        assert serialize(deserialize(source, Float32)) == data


def test_float32_nan_bits_in_a_nested_run_and_big_endian() -> None:
    cls = adhoc_class("uint8 a\nfloat32 b\nfloat32[2] c\nfloat32 d\n", "codec_test/msg/Nans")
    body = b"\x07\x00\x00\x00" + struct.pack("<IffI", 0x7F800001, 1.0, 2.0, 0xFF800002)
    data = HEADER + body
    assert serialize(deserialize(data, cls)) == data
    big = (
        bytes.fromhex("00000000")
        + b"\x07\x00\x00\x00"
        + struct.pack(">IffI", 0x7F800001, 1.0, 2.0, 0xFF800002)
    )
    assert serialize(deserialize(big, cls)) == data


def test_ordinary_float32_values_keep_their_exact_bytes() -> None:
    for value in (0.0, -0.0, 1.5, 3.4028234663852886e38, float("inf"), float("-inf")):
        data = HEADER + struct.pack("<f", value)
        assert serialize(deserialize(data, Float32)) == data
    assert serialize(Float32(data=float("nan"))) == HEADER + struct.pack("<I", 0x7FC00000)


BOUNDED = "string<=2 s\nwstring<=2 w\nstring<=2[<=2] l\n"


def test_bounds_count_utf8_bytes_and_utf16_units() -> None:
    cls = adhoc_class(BOUNDED, "codec_test/msg/Bounded")
    real = aiorobo.interface_from_definition("codec_test/msg/BoundedReal", BOUNDED)
    ok = real(s="é", w="😀", l=["é", "ab"])  # 2 bytes, 2 UTF-16 units
    assert deserialize(serialize(ok), real) == ok
    for values in ({"s": "éa"}, {"w": "😀a"}, {"l": ["abc"]}, {"l": ["éé"]}):
        with pytest.raises(ValueError, match=r"bound|at most"):
            real(**values)
    # the codec counts the same way, on values that skipped validation
    with pytest.raises(EncodeError, match="3 UTF-8 bytes exceed the bound 2"):
        serialize(cls(s="éa"))
    with pytest.raises(EncodeError, match="3 UTF-16 code units exceed the bound 2"):
        serialize(cls(w="😀a"))
    too_long = HEADER + b"\x04\x00\x00\x00" + "éa".encode() + b"\x00"
    with pytest.raises(DecodeError, match="3 UTF-8 bytes exceeds its bound 2"):
        deserialize(too_long + b"\x00" + bytes(4) + bytes(4), real)
