"""What ROS 2 accepts is accepted (and decoded as ROS 2 decodes it); the rest is refused at
file:line:column. (``test_idl_rosidl_reference`` checks the same texts against rosidl itself.)
"""

from __future__ import annotations

import keyword
import re
from pathlib import Path

import numpy as np
import pytest

import aiorobo
from aiorobo import InterfaceError, idl
from aiorobo.codegen import build_classes

PATH = "probe/msg/T.msg"
NUMERIC = "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64"


def _default(line: str) -> object:
    return idl.parse_message(line + "\n", "probe/msg/T").fields[0].default


def _refused(text: str) -> InterfaceError:
    with pytest.raises(InterfaceError) as info:
        idl.parse_message(text, "probe/msg/T", path=PATH)
    return info.value


@pytest.mark.parametrize("base", NUMERIC.split())
@pytest.mark.parametrize("array", ["[]", "[<=3]"])
def test_empty_default_on_every_primitive_sequence(base: str, array: str) -> None:
    spec = idl.parse_message(f"{base}{array} a []\nint8 after 7\n", "probe/msg/Empty")
    assert spec.fields[0].default == ()
    cls = build_classes([spec])["probe/msg/Empty"]
    msg = cls()
    assert isinstance(msg.a, np.ndarray) and msg.a.size == 0 and msg.after == 7
    assert aiorobo.serialize(msg) == bytes.fromhex("00010000 00000000 07")
    assert aiorobo.deserialize(aiorobo.serialize(msg), cls) == msg


def test_empty_default_on_string_sequences() -> None:
    spec = idl.parse_message("string[] a []\nstring<=3[<=2] b []\n", "probe/msg/Strs")
    msg = build_classes([spec])["probe/msg/Strs"]()
    assert msg.a == [] and msg.b == []


@pytest.mark.parametrize(
    ("line", "value"),
    [
        ('string[] a ["x",]', ("x",)),
        ("string[] a ['x', \"y\",]", ("x", "y")),
        ("string[] a [x, y,]", ("x", "y")),
        ('string<=3[<=2] a ["abc",]', ("abc",)),
    ],
)
def test_trailing_comma_in_string_array_defaults(line: str, value: tuple[str, ...]) -> None:
    assert _default(line) == value


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ('string[] a ["x", ]\n', 18, "blank space after the last ','"),
        ('string[] a ["x",,]\n', 17, "unexpected ','"),
        ("int32[] a [1, 2,]\n", 17, "element 2"),
        ("int32[] a [ ]\n", 13, "element 0"),
    ],
)
def test_what_rosidl_refuses_in_array_defaults(text: str, column: int, fragment: str) -> None:
    error = _refused(text)
    assert fragment in error.reason
    assert (error.path, error.line, error.column) == (PATH, 1, column)


@pytest.mark.parametrize(
    ("line", "value"),
    [
        (r'string s "a\tb"', "a\tb"),
        (r'string s "back\\slash"', "back\\slash"),
        (r'string s "\x41\x4a"', "AJ"),
        (r'string s "\101\60"', "A0"),
        (r'string s "a\\tb"', "a\tb"),  # decoded twice on the way, as in ROS 2
        (r'string s "\q"', "\\q"),
        (r'string s "é"', "é"),
        (r'string s "\xc3\xa9"', "é"),
        (r"string s 'it\'s'", "it's"),
        (r'wstring s "\x41"', "A"),
        (r'string[] s ["a\nb", "c\x41"]', ("a\nb", "cA")),
        (r'string[] s ["\u00e9", "\N{BULLET}"]', ("é", "\u2022")),
        (r"string[] s ['a\\b']", ("a\\b",)),
    ],
)
def test_escapes_decode_as_ros2_decodes_them(line: str, value: object) -> None:
    assert _default(line) == value


def test_escapes_in_constants_decode_too() -> None:
    spec = idl.parse_message('string GREETING="hi\\tthere\\x21"\n', "probe/msg/C")
    assert spec.constants[0].value == "hi\tthere!"
    assert spec.constants[0].value_text == '"hi\\tthere\\x21"'


@pytest.mark.parametrize(
    ("line", "column", "fragment"),
    [
        (r'string s "\n"', 10, "line break"),
        (r'string s "\x4"', 10, "bad escape"),
        (r'string s "tail\"', 10, "bad escape"),
        (r'string s "tail\\"', 10, "trailing backslash"),
        (r'string s "\u20ac"', 10, "Latin-1"),
        (r'string s "\u00e9"', 10, "not UTF-8"),
        (r'string S="\r"', 10, "line break"),
        (r'string S = "\x"', 12, "bad escape"),
        (r'string[] s ["\x4"]', 12, "not a Python literal"),
        (r'string[] s ["é"]', 12, "not UTF-8"),
        (r"float64[] a [1, inf]", 13, "not a Python literal"),
    ],
)
def test_escapes_ros2_refuses_are_refused_with_a_location(
    line: str, column: int, fragment: str
) -> None:
    error = _refused(line + "\n")
    assert fragment in error.reason and "ROS 2 refuses it" in error.reason
    assert (error.path, error.line, error.column) == (PATH, 1, column)


def test_string_default_bounds_count_wire_units() -> None:
    assert _default('string<=2 s "é"') == "é"  # 2 bytes
    assert "3 UTF-8 bytes" in _refused('string<=2 s "éa"\n').reason
    assert "3 UTF-16 code units" in _refused('wstring<=2 s "😀a"\n').reason


RESERVED = sorted({k for k in keyword.kwlist if k.islower()} | {"self"})


def test_every_python_keyword_and_self_is_refused_at_its_column() -> None:
    assert len(RESERVED) >= 33
    for name in RESERVED:
        error = _refused(f"int32 ok\nint32  {name} 1\n")
        assert (error.path, error.line, error.column) == (PATH, 2, 8), name
        assert "reserved in Python" in error.reason


@pytest.mark.parametrize(
    "name", ["model_config", "model_dump", "model_fields", "model_x", "copy", "json", "validate"]
)
def test_pydantic_names_are_refused(name: str) -> None:
    error = _refused(f"float64 {name}\n")
    assert "reserved by pydantic" in error.reason and (error.line, error.column) == (1, 9)


def test_every_name_a_field_would_shadow_is_refused() -> None:
    field_name = re.compile(r"(?!.*__)(?!.*_$)[a-z][a-z0-9_]*")
    shadowing = {n for n in dir(aiorobo.Message) if field_name.fullmatch(n)}
    assert len(shadowing) > 20 and all(idl.reserved_field_name(n) for n in shadowing)


def test_unknown_nested_type_names_file_line_and_field(tmp_path: Path) -> None:
    folder = tmp_path / "probe" / "msg"
    folder.mkdir(parents=True)
    (folder / "T.msg").write_text("int32 a\n  BasicTypez  b\n")
    with pytest.raises(InterfaceError) as info:
        aiorobo.load_interfaces(tmp_path / "probe")
    error = info.value
    assert (error.path, error.line, error.column) == (str(folder / "T.msg"), 2, 3)
    assert "unknown type probe/msg/BasicTypez" in error.reason and "field 'b'" in error.reason


@pytest.mark.parametrize(
    ("files", "where", "cycle"),
    [
        ({"Tree": "int32 v\nTree[] children\n"}, ("Tree", 2), "probe/Tree -> probe/Tree"),
        (
            {"A": "B[<=1] b\n", "B": "int8 x\nA[] a\n"},
            ("B", 2),
            "probe/A -> probe/B -> probe/A",
        ),
    ],
)
def test_recursive_messages_are_refused_at_the_closing_field(
    tmp_path: Path, files: dict[str, str], where: tuple[str, int], cycle: str
) -> None:
    folder = tmp_path / "probe" / "msg"
    folder.mkdir(parents=True)
    for name, text in files.items():
        (folder / f"{name}.msg").write_text(text)
    with pytest.raises(InterfaceError) as info:
        aiorobo.load_interfaces(tmp_path / "probe")
    error = info.value
    assert (error.path, error.line, error.column) == (str(folder / f"{where[0]}.msg"), where[1], 1)
    assert f"recursive message: {cycle}" in error.reason
    assert "cannot build a type that contains itself" in error.reason


def test_recursive_definition_text_is_refused_with_a_location() -> None:
    with pytest.raises(InterfaceError) as info:
        aiorobo.interface_from_definition("probe/msg/Tree", "int32 v\nTree[] children\n")
    assert (info.value.line, info.value.column) == (2, 1)
    assert "recursive message" in info.value.reason


def test_soft_keywords_and_builtin_names_are_ordinary_fields() -> None:
    text = "int32 match\nint32 case\nint32 type\nint32 print\nint32 cls\nint32 np\n"
    cls = build_classes([idl.parse_message(text, "probe/msg/Soft")])["probe/msg/Soft"]
    msg = cls(match=1, case=2, type=3, print=4, cls=5, np=6)
    assert aiorobo.deserialize(aiorobo.serialize(msg), cls) == msg and msg.np == 6
