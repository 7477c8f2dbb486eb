"""Malformed interface text: one InterfaceError naming path, line, column and the problem."""

from __future__ import annotations

import pytest

from aiorobo import InterfaceError
from aiorobo.idl import parse_action, parse_message, parse_service

PATH = "pkg/msg/T.msg"

CASES = [
    # (text, line, column, message fragment)
    ("int32 x\nint33 y\n", 2, 1, "unknown primitive type 'int33'"),
    ("float x\n", 1, 1, "unknown primitive type 'float'"),
    ("time t\n", 1, 1, "builtin_interfaces/Time"),
    ("duration d\n", 1, 1, "builtin_interfaces/Duration"),
    ("  int32\n", 1, 3, "expected 'TYPE NAME'"),
    ("int32 X y\n", 1, 7, "invalid field name 'X'"),
    ("int32 bad__name\n", 1, 7, "invalid field name"),
    ("int32 trailing_\n", 1, 7, "invalid field name"),
    ("int32 9lives\n", 1, 7, "invalid field name"),
    ("int32 x\nint64 x\n", 2, 7, "duplicate field name 'x' (first defined on line 1)"),
    ("int8 A=1\nint8 A=2\n", 2, 6, "duplicate constant name 'A'"),
    ("int32[ x\n", 1, 1, "bad array syntax"),
    ("int32] x\n", 1, 1, "bad array syntax"),
    ("int32[3]x y\n", 1, 1, "bad array syntax"),
    ("int32[3][4] x\n", 1, 1, "multi-dimensional"),
    ("int32[0] x\n", 1, 7, "size of an array must be an integer > 0"),
    ("int32[<=0] x\n", 1, 9, "bound of an array must be an integer > 0"),
    ("int32[-1] x\n", 1, 7, "size of an array"),
    ("int32[<=a] x\n", 1, 9, "bound of an array"),
    ("string<=0 s\n", 1, 9, "bound of string must be an integer > 0"),
    ("string<= s\n", 1, 9, "bound of string"),
    ("int32<=3 x\n", 1, 1, "only string and wstring take a <=N bound"),
    ("pkg/msg/Foo f\n", 1, 1, "three parts"),
    ("a/b/c/D f\n", 1, 1, "invalid type"),
    ("Bad_Pkg/Foo f\n", 1, 1, "invalid package name 'Bad_Pkg'"),
    ("pkg/foo f\n", 1, 1, "invalid type name 'foo'"),
    ("pkg/Foo_Bar f\n", 1, 1, "invalid type name"),
    ("Foo f 3\n", 1, 7, "nested fields cannot have default values"),
    ("int8 x 128\n", 1, 8, "int8 value must be an integer in [-128, 127]"),
    ("uint8 x -1\n", 1, 9, "uint8 value"),
    ("uint64 x 18446744073709551616\n", 1, 10, "uint64 value"),
    ("int32 x 1.5\n", 1, 9, "int32 value"),
    ("byte b 256\n", 1, 8, "byte value must be an integer in [0, 255]"),
    ("char c -1\n", 1, 8, "char value"),
    ("bool b yes\n", 1, 8, "bool value must be true/false/1/0"),
    ("float32 f 1e39\n", 1, 11, "out of the float32 range"),
    ("float64 f abc\n", 1, 11, "float64 value must be a number"),
    ("string<=2 s abc\n", 1, 13, "string<=2 allows 2"),
    ('string s "a"b"\n', 1, 12, "must be escaped"),
    ("int32[3] a [1, 2]\n", 1, 12, "needs exactly 3 elements, not 2"),
    ("int32[<=1] a [1, 2]\n", 1, 14, "allows at most 1 elements, not 2"),
    ("int32[] a 1, 2\n", 1, 11, "an array default must be written [a, b, ...]"),
    ("int32[] a [1, x]\n", 1, 15, "element 1: int32 value"),
    ("int32[] a [1,]\n", 1, 14, "element 1"),
    ('string[] a ["x", , "y"]\n', 1, 18, "empty element"),
    ('string[] a ["x\n', 1, 12, "array default must be written"),
    ('string[] a ["xy]\n', 1, 13, "unterminated"),
    ('string[] a ["x", ]\n', 1, 18, "blank space after the last ','"),
    ("int32[] a [1, 2,]\n", 1, 17, "element 2"),
    ('string<=1[] a ["xy"]\n', 1, 16, "element 0: string 'xy' has 2 characters"),
    ("int32[] A=1\n", 1, 1, "constants take a plain primitive type"),
    ("string<=3 A=1\n", 1, 1, "constants take a plain primitive type"),
    ("Foo A=1\n", 1, 1, "constants take a plain primitive type"),
    ("int32 lower=1\n", 1, 7, "invalid constant name 'lower'"),
    ('string s "a=b"\n', 1, 8, "makes the line a constant"),
    ("int32 A_=1\n", 1, 7, "invalid constant name"),
    ("int32 A=\n", 1, 9, "bad value for constant 'A'"),
    ("uint8 A=300\n", 1, 9, "uint8 value"),
    ("---\n", 1, 1, "expected 'TYPE NAME'"),
    ("int32 x\n\t\tbad line here\n", 2, 3, "unknown primitive type 'bad'"),
    (
        "int32 x " + "9" * 90 + "\n",
        1,
        9,
        "int32 value",
    ),
]


@pytest.mark.parametrize(("text", "line", "column", "fragment"), CASES)
def test_message_errors(text: str, line: int, column: int, fragment: str) -> None:
    with pytest.raises(InterfaceError) as info:
        parse_message(text, "pkg/msg/T", path=PATH)
    error = info.value
    assert fragment in error.reason
    assert (error.path, error.line, error.column) == (PATH, line, column)
    assert str(error).startswith(f"{PATH}:{line}:{column}: ")


@pytest.mark.parametrize(
    "name", ["pkg/T", "pkg/msg/t", "Pkg/msg/T", "pkg/idl/T", "pkg/msg/T/U", "pkg__x/msg/T"]
)
def test_bad_type_names(name: str) -> None:
    with pytest.raises(InterfaceError):
        parse_message("int32 x\n", name)


def test_non_text_input() -> None:
    with pytest.raises(InterfaceError, match="must be a str"):
        parse_message(b"int32 x", "pkg/msg/T")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        ("int32 a\n", 1, "found: none"),
        ("int32 a\n--- \nint32 b\n", 3, "found: none"),
        ("---\n---\n", 2, "found: 1, 2"),
    ],
)
def test_service_separator_errors(text: str, line: int, fragment: str) -> None:
    with pytest.raises(InterfaceError) as info:
        parse_service(text, "pkg/srv/S", path="pkg/srv/S.srv")
    assert fragment in info.value.reason and "exactly 1" in info.value.reason
    assert (info.value.path, info.value.line) == ("pkg/srv/S.srv", line)


@pytest.mark.parametrize(("text", "line"), [("int32 a\n---\nint32 b\n", 3), ("---\n---\n---\n", 3)])
def test_action_separator_errors(text: str, line: int) -> None:
    with pytest.raises(InterfaceError, match="exactly 2") as info:
        parse_action(text, "pkg/action/A", path="pkg/action/A.action")
    assert info.value.line == line


def test_errors_in_service_parts_use_file_lines() -> None:
    with pytest.raises(InterfaceError) as info:
        parse_service("int32 a\n---\n# c\nint32 b\nint32 b\n", "pkg/srv/S", path="S.srv")
    assert (info.value.line, info.value.column) == (5, 7)


def test_errors_in_action_parts_use_file_lines() -> None:
    with pytest.raises(InterfaceError) as info:
        parse_action("int32 a\n---\n---\nuint8 x 256\n", "pkg/action/A", path="A.action")
    assert (info.value.line, info.value.column) == (4, 9)


def test_service_and_action_names_are_checked() -> None:
    with pytest.raises(InterfaceError, match="namespace must be 'srv'"):
        parse_service("---\n", "pkg/msg/S")
    with pytest.raises(InterfaceError, match="namespace must be 'action'"):
        parse_action("---\n---\n", "pkg/srv/A")
