"""Parameter values and types, as rcl_interfaces defines them (stdlib only).

A parameter value is a bool, an int (64-bit), a float, a str, bytes, or a homogeneous list of
bools, ints, floats or strs. Values are stored normalized: arrays as tuples (so a stored value
can be shared safely) and handed out as new lists.
"""

from __future__ import annotations

import enum
import numbers
import re
from collections.abc import Sequence

from aiorobo._errors import ParameterError

__all__ = [
    "ParameterType",
    "StoredValue",
    "normalize_value",
    "public_value",
    "validate_parameter_name",
]

INT64_MIN = -(2**63)
INT64_MAX = 2**63 - 1

StoredValue = bool | int | float | str | bytes | tuple[object, ...] | None
"""A value as the store keeps it (arrays as tuples; ``None`` when not set)."""

_NAME = re.compile(r"[A-Za-z0-9_/]+(?:\.[A-Za-z0-9_/]+)*")


class ParameterType(enum.IntEnum):
    """The type of a parameter value (``rcl_interfaces/msg/ParameterType``)."""

    NOT_SET = 0
    BOOL = 1
    INTEGER = 2
    DOUBLE = 3
    STRING = 4
    BYTE_ARRAY = 5
    BOOL_ARRAY = 6
    INTEGER_ARRAY = 7
    DOUBLE_ARRAY = 8
    STRING_ARRAY = 9

    @classmethod
    def of(cls, value: object) -> ParameterType:
        """The type of ``value``; ``None`` is NOT_SET. Raises ParameterError for others."""
        return normalize_value(value)[0]

    @property
    def is_array(self) -> bool:
        """True for the list types (BYTE_ARRAY is bytes, not a list)."""
        return self in _ELEMENT_OF


_ELEMENT_OF = {
    ParameterType.BOOL_ARRAY: ParameterType.BOOL,
    ParameterType.INTEGER_ARRAY: ParameterType.INTEGER,
    ParameterType.DOUBLE_ARRAY: ParameterType.DOUBLE,
    ParameterType.STRING_ARRAY: ParameterType.STRING,
}
_ARRAY_OF = {element: array for array, element in _ELEMENT_OF.items()}


def validate_parameter_name(name: object) -> str:
    """Check a parameter name: dot-separated tokens of letters, digits, ``_`` (and ``/``, as
    in rclcpp's ``qos_overrides./topic.publisher.depth``)."""
    if not isinstance(name, str):
        raise ParameterError(f"a parameter name must be a str, not {type(name).__name__}")
    if not name:
        raise ParameterError("a parameter name must not be empty")
    if not _NAME.fullmatch(name):
        bad = next((c for c in name if not (c.isascii() and (c.isalnum() or c in "_/."))), None)
        why = f"character {bad!r} is not allowed" if bad else "empty token between '.'"
        raise ParameterError(
            f"invalid parameter name {name!r}: {why} (use letters, digits, '_' and '.' "
            "between tokens)"
        )
    return name


def _scalar(value: object) -> tuple[ParameterType, bool | int | float | str] | None:
    if isinstance(value, bool):
        return ParameterType.BOOL, value
    if isinstance(value, str):
        return ParameterType.STRING, value
    if isinstance(value, numbers.Integral):
        number = int(value)
        if not INT64_MIN <= number <= INT64_MAX:
            raise ParameterError(f"integer {number} does not fit in 64 bits")
        return ParameterType.INTEGER, number
    if isinstance(value, numbers.Real):
        return ParameterType.DOUBLE, float(value)
    return None


def _describe(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _array(
    items: Sequence[object], expected: ParameterType | None
) -> tuple[ParameterType, tuple[object, ...]]:
    if not items:
        if expected is None or not expected.is_array:
            raise ParameterError(
                "an empty list has no element type: declare the parameter with "
                "type=ParameterType.<X>_ARRAY"
            )
        return expected, ()
    scalars = []
    for item in items:
        scalar = _scalar(item)
        if scalar is None:
            raise ParameterError(
                f"list element {_describe(item)} of type {type(item).__name__} is not a "
                "parameter value (lists hold bools, ints, floats or strs)"
            )
        scalars.append(scalar)
    kinds = {kind for kind, _ in scalars}
    if kinds == {ParameterType.INTEGER, ParameterType.DOUBLE} or (
        kinds == {ParameterType.INTEGER} and expected is ParameterType.DOUBLE_ARRAY
    ):
        return ParameterType.DOUBLE_ARRAY, tuple(float(v) for _, v in scalars)
    if len(kinds) != 1:
        names = ", ".join(sorted(kind.name for kind in kinds))
        raise ParameterError(f"a list parameter must be homogeneous, this one mixes {names}")
    return _ARRAY_OF[kinds.pop()], tuple(v for _, v in scalars)


def normalize_value(
    value: object, expected: ParameterType | None = None
) -> tuple[ParameterType, StoredValue]:
    """``(type, stored value)`` for a Python value, or ParameterError saying why it is not one.

    ``expected`` only widens: an int becomes a float for a DOUBLE parameter (ints in a list for
    DOUBLE_ARRAY), and an empty list takes the expected array type.
    """
    if value is None:
        return ParameterType.NOT_SET, None
    scalar = _scalar(value)
    if scalar is not None:
        kind, number = scalar
        if kind is ParameterType.INTEGER and expected is ParameterType.DOUBLE:
            return ParameterType.DOUBLE, float(number)
        return scalar
    if isinstance(value, bytes | bytearray | memoryview):
        return ParameterType.BYTE_ARRAY, bytes(value)
    tolist = getattr(value, "tolist", None)
    if callable(tolist) and not isinstance(value, Sequence):
        value = tolist()  # a numpy array
    if isinstance(value, list | tuple):
        return _array(value, expected)
    raise ParameterError(
        f"{_describe(value)} of type {type(value).__name__} is not a parameter value "
        "(use bool, int, float, str, bytes or a list of bool/int/float/str)"
    )


def public_value(value: StoredValue) -> object:
    """The value as the API hands it out: arrays as new lists."""
    return list(value) if isinstance(value, tuple) else value
