"""The .msg grammar: types, arrays, bounds, defaults, constants, comments, references."""

from __future__ import annotations

import math

import pytest

from aiorobo.idl import PRIMITIVE_TYPES, ArrayKind, Constant, FieldType, parse_message


def one_field(line: str, name: str = "pkg/msg/T") -> tuple[FieldType, object]:
    spec = parse_message(line + "\n", name)
    (field,) = spec.fields
    return field.type, field.default


@pytest.mark.parametrize("primitive", sorted(PRIMITIVE_TYPES))
def test_every_primitive_scalar_and_arrays(primitive: str) -> None:
    assert one_field(f"{primitive} x")[0] == FieldType(primitive)
    assert one_field(f"{primitive}[3] x")[0] == FieldType(primitive, ArrayKind.FIXED, 3)
    assert one_field(f"{primitive}[] x")[0] == FieldType(primitive, ArrayKind.UNBOUNDED)
    assert one_field(f"{primitive}[<=4] x")[0] == FieldType(primitive, ArrayKind.BOUNDED, 4)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("string<=5 s", FieldType("string", string_bound=5)),
        ("wstring<=9 s", FieldType("wstring", string_bound=9)),
        ("string<=5[<=3] s", FieldType("string", ArrayKind.BOUNDED, 3, 5)),
        ("string<=5[] s", FieldType("string", ArrayKind.UNBOUNDED, None, 5)),
        ("wstring<=2[4] s", FieldType("wstring", ArrayKind.FIXED, 4, 2)),
        ("string[4] s", FieldType("string", ArrayKind.FIXED, 4)),
    ],
)
def test_bounded_strings(text: str, expected: FieldType) -> None:
    assert one_field(text)[0] == expected


@pytest.mark.parametrize(
    "text", ["string<=5[<=3]", "int8[7]", "geometry_msgs/Point[]", "pkg/Local", "wstring<=2"]
)
def test_type_str_round_trips_the_spelling(text: str) -> None:
    assert str(one_field(f"{text} x")[0]) == text


def test_type_str_keeps_three_parts_outside_msg() -> None:
    assert str(FieldType("pkg/srv/X_Request", ArrayKind.BOUNDED, 1)) == "pkg/srv/X_Request[<=1]"


def test_references_resolve_into_the_msg_namespace() -> None:
    spec = parse_message(
        "Header h\nstd_msgs/Header g\ngeometry_msgs/Point[<=2] p\n", "my_pkg/srv/Foo_Request"
    )
    assert [f.type.base for f in spec.fields] == [
        "my_pkg/msg/Header",  # no ROS 1 Header alias in ROS 2
        "std_msgs/msg/Header",
        "geometry_msgs/msg/Point",
    ]
    assert spec.nested_names() == (
        "my_pkg/msg/Header",
        "std_msgs/msg/Header",
        "geometry_msgs/msg/Point",
    )


def test_comments_tabs_and_blank_lines() -> None:
    text = (
        "# file comment\n"
        "\n"
        "int32\tx\t5   # trailing [m]\n"
        "   # indented comment\n"
        'string s "a#b"\n'
        "uint8 C = 3#constant comment\n"
    )
    spec = parse_message(text, "pkg/msg/T")
    assert [(f.name, f.default) for f in spec.fields] == [("x", 5), ("s", '"a')]
    assert spec.constants == (Constant("C", "uint8", 3, "3"),)
    assert spec.source == text
    assert (spec.fields[0].line, spec.fields[1].line) == (3, 5)


def test_empty_message() -> None:
    spec = parse_message("# only a comment\n\n", "std_msgs/msg/Empty")
    assert spec.fields == ()
    assert [f.name for f in spec.wire_fields] == ["structure_needs_at_least_one_member"]


@pytest.mark.parametrize(
    ("line", "default"),
    [
        ("bool b true", True),
        ("bool b FALSE", False),
        ("bool b 1", True),
        ("bool b 0", False),
        ("int8 i -128", -128),
        ("uint8 i 255", 255),
        ("int64 i -9223372036854775808", -(2**63)),
        ("uint64 i 18446744073709551615", 2**64 - 1),
        ("int32 i 0x1F", 31),
        ("int32 i 0o17", 15),
        ("int32 i 0b101", 5),
        ("int32 i 010", 10),
        ("byte b 255", b"\xff"),
        ("char c 65", 65),
        ("float64 f 1", 1.0),
        ("float64 f -1e-3", -0.001),
        ("float32 f 3.4e38", 3.4e38),
        ("float64 f 1e308", 1e308),
        ("string s John Doe", "John Doe"),
        ('string s "John Doe"', "John Doe"),
        ("string s 'it\\'s'", "it's"),
        ('string<=3 s "abc"', "abc"),
        ("int32[] a [-200, -100, 0, 100, 200]", (-200, -100, 0, 100, 200)),
        ("int32[] a []", ()),
        ("float64[3] a [1, 2.5, -3]", (1.0, 2.5, -3.0)),
        ("uint8[<=3] a [1,2]", (1, 2)),
        ("bool[2] a [true, 0]", (True, False)),
        ("byte[2] a [0, 255]", (b"\x00", b"\xff")),
        ("string[] names [\"a\", 'b,c', d]", ("a", "b,c", "d")),
        ('string[<=2] names ["x, y"]', ("x, y",)),
        ('string<=2[] names ["ab", cd]', ("ab", "cd")),
        ('string[] q ["say \\"hi"]', ('say "hi',)),
    ],
)
def test_default_values(line: str, default: object) -> None:
    value = one_field(line)[1]
    assert value == default
    assert type(value) is type(default)


def test_float_specials() -> None:
    assert one_field("float64 f inf")[1] == math.inf
    value = one_field("float32 f nan")[1]
    assert isinstance(value, float) and math.isnan(value)


def test_default_text_is_kept() -> None:
    spec = parse_message("int32[] a   [1, 2]  \n", "pkg/msg/T")
    assert spec.fields[0].default_text == "[1, 2]"


@pytest.mark.parametrize(
    ("line", "constant"),
    [
        ("int8 STATUS_UNKNOWN   = 0", Constant("STATUS_UNKNOWN", "int8", 0, "0")),
        ("int8 X=-2", Constant("X", "int8", -2, "-2")),
        ("bool B=True", Constant("B", "bool", True, "True")),
        ("string S='hello world'", Constant("S", "string", "hello world", "'hello world'")),
        ('string S="a \\"b\\""', Constant("S", "string", 'a "b"', '"a \\"b\\""')),
        ("string S=plain text", Constant("S", "string", "plain text", "plain text")),
        ("string S=", Constant("S", "string", "", "")),
        ("byte B=7", Constant("B", "byte", b"\x07", "7")),
        ("char C=0x41", Constant("C", "char", 65, "0x41")),
        ("float32 F=1.5", Constant("F", "float32", 1.5, "1.5")),
        (
            "uint64 U2_X=18446744073709551615",
            Constant("U2_X", "uint64", 2**64 - 1, "18446744073709551615"),
        ),
    ],
)
def test_constants(line: str, constant: Constant) -> None:
    spec = parse_message(line + "\n", "pkg/msg/T")
    assert spec.fields == ()
    assert spec.constants == (constant,)


def test_shipped_goal_status_constants(shipped: object) -> None:
    from aiorobo.idl import InterfaceSet, MessageSpec

    assert isinstance(shipped, InterfaceSet)
    spec = shipped["action_msgs/msg/GoalStatus"]
    assert isinstance(spec, MessageSpec)
    assert [(c.name, c.value) for c in spec.constants][:2] == [
        ("STATUS_UNKNOWN", 0),
        ("STATUS_ACCEPTED", 1),
    ]
    nav = shipped["sensor_msgs/msg/NavSatStatus"]
    assert isinstance(nav, MessageSpec)
    assert nav.fields[0].default == -2


def test_field_and_derived_names_are_validated_like_rosidl() -> None:
    spec = parse_message("int32 a1_b2\npkg/Foo_Request r\n", "pkg/action/Fib_SendGoal_Request")
    assert spec.fields[1].type.base == "pkg/msg/Foo_Request"
