"""Parameter types, value normalization, names and ranges."""

from __future__ import annotations

import math

import pytest

from aiorobo._errors import ParameterError
from aiorobo.params import (
    FloatingPointRange,
    IntegerRange,
    ParameterType,
    normalize_value,
    validate_parameter_name,
)


def test_parameter_type_numbers_mirror_rcl_interfaces() -> None:
    assert [(t.name, t.value) for t in ParameterType] == [
        ("NOT_SET", 0),
        ("BOOL", 1),
        ("INTEGER", 2),
        ("DOUBLE", 3),
        ("STRING", 4),
        ("BYTE_ARRAY", 5),
        ("BOOL_ARRAY", 6),
        ("INTEGER_ARRAY", 7),
        ("DOUBLE_ARRAY", 8),
        ("STRING_ARRAY", 9),
    ]


@pytest.mark.parametrize(
    ("value", "kind"),
    [
        (None, ParameterType.NOT_SET),
        (True, ParameterType.BOOL),
        (0, ParameterType.INTEGER),
        (2**63 - 1, ParameterType.INTEGER),
        (-(2**63), ParameterType.INTEGER),
        (1.5, ParameterType.DOUBLE),
        (math.inf, ParameterType.DOUBLE),
        ("x", ParameterType.STRING),
        (b"\x00\x01", ParameterType.BYTE_ARRAY),
        (bytearray(b"ab"), ParameterType.BYTE_ARRAY),
        ([True, False], ParameterType.BOOL_ARRAY),
        ([1, 2], ParameterType.INTEGER_ARRAY),
        ((1, 2), ParameterType.INTEGER_ARRAY),
        ([1.0, 2.5], ParameterType.DOUBLE_ARRAY),
        ([1, 2.5], ParameterType.DOUBLE_ARRAY),
        (["a", "b"], ParameterType.STRING_ARRAY),
    ],
)
def test_parameter_type_of(value: object, kind: ParameterType) -> None:
    assert ParameterType.of(value) is kind


def test_bool_is_not_an_integer() -> None:
    assert normalize_value(True) == (ParameterType.BOOL, True)
    with pytest.raises(ParameterError, match="mixes BOOL, INTEGER"):
        normalize_value([True, 1])


def test_numpy_values_are_accepted() -> None:
    numpy = pytest.importorskip("numpy")
    assert normalize_value(numpy.int32(4)) == (ParameterType.INTEGER, 4)
    assert normalize_value(numpy.float32(0.5)) == (ParameterType.DOUBLE, 0.5)
    assert normalize_value(numpy.array([1, 2])) == (ParameterType.INTEGER_ARRAY, (1, 2))


def test_values_are_stored_as_tuples_and_widened_only() -> None:
    assert normalize_value([1, 2]) == (ParameterType.INTEGER_ARRAY, (1, 2))
    assert normalize_value(3, ParameterType.DOUBLE) == (ParameterType.DOUBLE, 3.0)
    assert normalize_value([3], ParameterType.DOUBLE_ARRAY) == (ParameterType.DOUBLE_ARRAY, (3.0,))
    assert normalize_value(3.0, ParameterType.INTEGER) == (ParameterType.DOUBLE, 3.0)
    assert normalize_value([], ParameterType.STRING_ARRAY) == (ParameterType.STRING_ARRAY, ())


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        (2**63, "does not fit in 64 bits"),
        (-(2**63) - 1, "does not fit in 64 bits"),
        ({"a": 1}, "dict is not a parameter value"),
        ([[1]], "list element [1] of type list"),
        ([1, "a"], "mixes INTEGER, STRING"),
        ([], "empty list has no element type"),
        (object(), "object is not a parameter value"),
        (1j, "complex is not a parameter value"),
    ],
)
def test_bad_values_are_rejected_clearly(value: object, fragment: str) -> None:
    with pytest.raises(ParameterError) as caught:
        normalize_value(value)
    assert fragment in str(caught.value)


@pytest.mark.parametrize(
    "name", ["a", "a.b.c", "_x", "motor_1.kp", "qos_overrides./chatter.publisher.depth", "0"]
)
def test_valid_parameter_names(name: str) -> None:
    assert validate_parameter_name(name) == name


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("", "must not be empty"),
        ("a..b", "empty token"),
        (".a", "empty token"),
        ("a.", "empty token"),
        ("a b", "character ' '"),
        ("a-b", "character '-'"),
        (3, "must be a str"),
    ],
)
def test_invalid_parameter_names(name: object, fragment: str) -> None:
    with pytest.raises(ParameterError) as caught:
        validate_parameter_name(name)
    assert fragment in str(caught.value)


def test_integer_range_is_inclusive_with_steps_from_the_start() -> None:
    stepped = IntegerRange(1, 10, 3)
    assert [v for v in range(-1, 13) if stepped.contains(v)] == [1, 4, 7, 10]
    assert IntegerRange(0, 9, 4).contains(9)  # to_value is always allowed
    assert not IntegerRange(0, 9, 4).contains(6)
    assert IntegerRange(-5, 5).contains(-5) and IntegerRange(-5, 5).contains(5)
    assert not IntegerRange(-5, 5).contains(6)


def test_floating_point_range_uses_a_tolerance() -> None:
    tenth = FloatingPointRange(0.0, 1.0, 0.1)
    assert tenth.contains(0.1 * 3)
    assert tenth.contains(0.7)
    assert not tenth.contains(0.75)
    assert tenth.contains(1.0) and tenth.contains(0.0)
    assert not tenth.contains(1.0000001)
    assert not tenth.contains(-0.0001)
    assert FloatingPointRange(0.0, 1.0).contains(0.123456)
    assert FloatingPointRange(0, 2).from_value == 0.0  # ints are stored as floats
    assert FloatingPointRange(-math.inf, 0).contains(-1e300)


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda: IntegerRange(5, 1), "from_value 5 > 1"),
        (lambda: IntegerRange(0, 1, -1), "step must be >= 0"),
        (lambda: IntegerRange(0, 1.5), "needs ints"),  # type: ignore[arg-type]
        (lambda: IntegerRange(True, 2), "needs ints"),
        (lambda: FloatingPointRange(1.0, 0.0), "from_value 1.0 > 0.0"),
        (lambda: FloatingPointRange(0.0, 1.0, -0.1), "step must be >= 0"),
        (lambda: FloatingPointRange(0.0, math.nan), "must not be NaN"),
    ],
)
def test_bad_ranges_are_rejected(make: object, fragment: str) -> None:
    with pytest.raises(ParameterError) as caught:
        make()  # type: ignore[operator]
    assert fragment in str(caught.value)
