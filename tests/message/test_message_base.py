"""The Message base: validation, numpy arrays, sealing, copies, equality, repr, JSON schema."""

from __future__ import annotations

import pickle
import timeit

import numpy as np
import pytest
from pydantic import ValidationError

from aiorobo._errors import SealedMessageError
from aiorobo._message import Message, SealedList
from tests.message.handmade_types import Everything, Holder, Point


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("i8", 128),
        ("i8", -129),
        ("i8", "1"),
        ("i8", 1.0),
        ("i8", True),
        ("u64", -1),
        ("u64", 2**64),
        ("c", 256),
        ("b", b"ab"),
        ("b", 256),
        ("f32", 1e39),
        ("flag", 1),
        ("text", b"x"),
        ("u8s", [256]),
        ("u8s", [-1]),
        ("u8s", [1.5]),
        ("u8s", "abc"),
        ("u8s", np.zeros((2, 2), np.uint8)),
        ("fixed3", [1, 2]),
        ("fixed3", [1, 2, 3, 4]),
        ("upto2", [1, 2, 3]),
        ("upto2", [40000]),
        ("bools", [1, 0]),
        ("names", ["abcd"]),
        ("names", ["a", "b", "c"]),
        ("points", [1]),
        ("nope", 1),
    ],
)
def test_invalid_values_are_rejected(field: str, value: object) -> None:
    with pytest.raises(ValidationError) as info:
        Everything(**{field: value})
    assert info.value.errors()[0]["loc"][0] == field


def test_valid_edge_values() -> None:
    m = Everything(i8=-128, u64=2**64 - 1, c=255, b=255, f32=float("inf"), u8s=b"\x01\xff")
    assert m.b == b"\xff" and m.u64 == 2**64 - 1
    assert m.f32 == float("inf")
    assert np.isnan(Everything(f32=float("nan")).f32)
    assert Everything(i8=np.int16(-3)).i8 == -3 and type(Everything(i8=np.int16(3)).i8) is int
    assert Everything(f32=np.float64(0.5)).f32 == 0.5
    assert m.u8s.tolist() == [1, 255] and m.u8s.dtype == np.uint8


def test_arrays_keep_dtype_and_identity() -> None:
    data = np.arange(5, dtype=np.uint8)
    m = Everything(u8s=data, fixed3=(1, 2, 3), upto2=[1, 2], bools=[True, False])
    assert m.u8s is data  # no copy for a matching ndarray
    assert m.fixed3.dtype == np.float32 and m.fixed3.tolist() == [1.0, 2.0, 3.0]
    assert m.upto2.dtype == np.int16
    assert m.bools.dtype == np.bool_
    assert Everything(u8s=np.arange(3, dtype=np.int64)).u8s.dtype == np.uint8
    assert Everything().fixed3.tolist() == [0.0, 0.0, 0.0]
    assert Everything().fixed3 is not Everything().fixed3  # fresh default per instance
    m.u8s = [7, 8]  # type: ignore[assignment]  # assignment validates and converts
    assert m.u8s.dtype == np.uint8 and m.u8s.tolist() == [7, 8]
    with pytest.raises(ValidationError):
        m.fixed3 = [1.0]  # type: ignore[assignment]


def test_seal_is_recursive_and_blocks_mutation() -> None:
    m = Everything(u8s=[1, 2], names=["a"], points=[Point(x=1.0)])
    m._seal()
    assert m._is_sealed() and m.holder._is_sealed() and m.holder.point._is_sealed()
    assert m.points[0]._is_sealed()
    assert not m.u8s.flags.writeable and not m.fixed3.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        m.u8s[0] = 3
    with pytest.raises(SealedMessageError, match=r"model_copy\(\) or build a new message"):
        m.i8 = 1
    with pytest.raises(AttributeError):  # SealedMessageError is an AttributeError
        m.holder.point.x = 2.0
    assert isinstance(m.names, SealedList)
    for mutate in (
        lambda: m.names.append("b"),
        lambda: m.points.pop(),
        lambda: m.names.__setitem__(0, "z"),
        lambda: m.points.clear(),
    ):
        with pytest.raises(SealedMessageError):
            mutate()
    assert m.names == ["a"]


def test_seal_does_not_freeze_the_callers_array() -> None:
    data = np.zeros(3, np.uint8)
    m = Everything(u8s=data)
    m._seal()
    assert data.flags.writeable and not m.u8s.flags.writeable
    assert np.shares_memory(data, m.u8s)


def test_reseal_is_constant_time() -> None:
    small = Point()
    big = Everything(points=[Point() for _ in range(2000)])
    small._seal()
    big._seal()
    n = 20000
    t_small = min(timeit.repeat(small._seal, number=n, repeat=3))
    t_big = min(timeit.repeat(big._seal, number=n, repeat=3))
    assert t_big < 3 * t_small  # a sealed message does not walk its 2000 children again


def test_model_copy_is_unsealed_deep_and_writable() -> None:
    m = Everything(u8s=[1, 2], names=["a"], points=[Point(x=1.0)])
    m._seal()
    c = m.model_copy()
    assert not c._is_sealed() and not c.points[0]._is_sealed() and not c.holder._is_sealed()
    assert c.u8s.flags.writeable and not np.shares_memory(c.u8s, m.u8s)
    assert type(c.names) is list
    c.u8s[0] = 9
    c.names.append("b")
    c.holder.point.x = 5.0
    assert m.u8s[0] == 1 and m.names == ["a"] and m.holder.point.x == 0.0
    updated = m.model_copy(update={"i8": 3})
    assert updated.i8 == 3 and not updated._is_sealed()


def test_pickle_roundtrip_of_sealed_message() -> None:
    m = Everything(u8s=[1, 2], names=["a"])
    m._seal()
    back = pickle.loads(pickle.dumps(m))
    assert back == m


def test_equality_with_arrays() -> None:
    a = Everything(u8s=[1, 2, 3], points=[Point(x=1.0)])
    b = Everything(u8s=np.array([1, 2, 3], np.uint8), points=[Point(x=1.0)])
    assert a == b
    b.u8s = [1, 2, 4]  # type: ignore[assignment]
    assert a != b
    assert Everything(u8s=[1, 2]) != Everything(u8s=[1, 2, 3])
    assert Point(x=1.0) != Holder()
    with pytest.raises(TypeError):
        hash(a)


def test_repr_summarizes_large_arrays() -> None:
    small = repr(Everything(u8s=[1, 2, 3]))
    assert "u8s=array([1, 2, 3], dtype=uint8)" in small
    big = repr(Everything(u8s=np.arange(100000) % 256))
    assert "size=100000" in big and "..." in big and len(big) < 600


def test_ipython_pretty_printer() -> None:
    class Printer:
        def __init__(self) -> None:
            self.out = ""

        def text(self, s: str) -> None:
            self.out += s

    p = Printer()
    Point(x=1.5)._repr_pretty_(p, cycle=False)
    assert p.out == "Point(x=1.5, y=0.0, z=0.0)"


def test_dump_json_and_schema() -> None:
    m = Everything(u8s=[1, 2], b=7, points=[Point(y=2.0)])
    dumped = m.model_dump()
    assert dumped["u8s"] == [1, 2] and dumped["points"] == [{"x": 0.0, "y": 2.0, "z": 0.0}]
    text = m.model_dump_json()
    assert '"u8s":[1,2]' in text and '"b":7' in text
    assert Everything.model_validate_json(text) == m
    schema = Everything.model_json_schema()
    props = schema["properties"]
    assert props["u8s"]["type"] == "array"
    assert props["u8s"]["items"] == {"type": "integer", "minimum": 0, "maximum": 255}
    assert props["fixed3"]["minItems"] == 3 and props["fixed3"]["maxItems"] == 3
    assert props["upto2"]["maxItems"] == 2 and "minItems" not in props["upto2"]
    assert props["bools"]["items"] == {"type": "boolean"}
    assert props["names"]["items"]["maxLength"] == 3


def test_construct_trusted_and_nested_classes() -> None:
    arr = np.arange(3, dtype=np.uint8)
    arr.flags.writeable = False
    values = Everything().model_dump()
    values.update(u8s=arr, fixed3=np.zeros(3, np.float32), upto2=np.zeros(0, np.int16))
    values.update(bools=np.zeros(0, np.bool_), b=b"\x01", points=[], holder=Holder())
    m = Everything._construct_trusted(values)
    assert m.u8s is arr and m.b == b"\x01"
    assert m == Everything(u8s=[0, 1, 2], b=1)
    m._seal()
    assert m._is_sealed()
    assert Everything._nested_classes() == {"points": Point, "holder": Holder}
    assert Point._nested_classes() == {}
    assert issubclass(Everything, Message)
