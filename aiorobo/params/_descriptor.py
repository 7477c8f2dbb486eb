"""Parameter descriptors and ranges, mirroring ``rcl_interfaces/msg/ParameterDescriptor``."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

from aiorobo._errors import ParameterError
from aiorobo.params._values import ParameterType, StoredValue

__all__ = [
    "FloatingPointRange",
    "IntegerRange",
    "ParameterDescriptor",
    "SetResult",
    "coerce_range",
    "range_violation",
]

# rclcpp compares doubles within 100 ULPs-ish of their magnitude.
_ULP_TOLERANCE = sys.float_info.epsilon * 100


def _doubles_equal(a: float, b: float) -> bool:
    return a == b or abs(a - b) <= _ULP_TOLERANCE * abs(a + b)


@dataclass(frozen=True, slots=True)
class IntegerRange:
    """Inclusive ``[from_value, to_value]``; with ``step`` > 0 a value must also be
    ``from_value + n * step`` (``to_value`` itself is always allowed), as in rcl."""

    from_value: int
    to_value: int
    step: int = 0

    def __post_init__(self) -> None:
        for value in (self.from_value, self.to_value, self.step):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError(f"IntegerRange needs ints, got {value!r}")
        if self.from_value > self.to_value:
            raise ParameterError(f"IntegerRange from_value {self.from_value} > {self.to_value}")
        if self.step < 0:
            raise ParameterError(f"IntegerRange step must be >= 0, got {self.step}")

    def contains(self, value: int) -> bool:
        """Whether ``value`` is inside the range and on its step."""
        if not self.from_value <= value <= self.to_value:
            return False
        return (
            self.step == 0 or value == self.to_value or (value - self.from_value) % self.step == 0
        )

    def __str__(self) -> str:
        step = f" step {self.step}" if self.step else ""
        return f"[{self.from_value}, {self.to_value}]{step}"


@dataclass(frozen=True, slots=True)
class FloatingPointRange:
    """Inclusive ``[from_value, to_value]`` with an optional ``step``, compared with rclcpp's
    tolerance so ``0.1 * 3`` counts as on a step of ``0.1``."""

    from_value: float
    to_value: float
    step: float = 0.0

    def __post_init__(self) -> None:
        for value in (self.from_value, self.to_value, self.step):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ParameterError(f"FloatingPointRange needs numbers, got {value!r}")
            if math.isnan(value):
                raise ParameterError("FloatingPointRange bounds and step must not be NaN")
        object.__setattr__(self, "from_value", float(self.from_value))
        object.__setattr__(self, "to_value", float(self.to_value))
        object.__setattr__(self, "step", float(self.step))
        if self.from_value > self.to_value:
            raise ParameterError(
                f"FloatingPointRange from_value {self.from_value} > {self.to_value}"
            )
        if self.step < 0:
            raise ParameterError(f"FloatingPointRange step must be >= 0, got {self.step}")

    def contains(self, value: float) -> bool:
        """Whether ``value`` is inside the range and (within tolerance) on its step."""
        if _doubles_equal(value, self.from_value) or _doubles_equal(value, self.to_value):
            return True
        if not self.from_value < value < self.to_value:
            return False
        if self.step == 0.0:
            return True
        steps = round((value - self.from_value) / self.step)
        return _doubles_equal(value, self.from_value + steps * self.step)

    def __str__(self) -> str:
        step = f" step {self.step:g}" if self.step else ""
        return f"[{self.from_value:g}, {self.to_value:g}]{step}"


Range = IntegerRange | FloatingPointRange


@dataclass(frozen=True, slots=True)
class ParameterDescriptor:
    """What a parameter is and which values it accepts."""

    name: str
    type: ParameterType
    description: str = ""
    additional_constraints: str = ""
    read_only: bool = False
    dynamic_typing: bool = False
    integer_range: IntegerRange | None = None
    floating_point_range: FloatingPointRange | None = None


@dataclass(frozen=True, slots=True)
class SetResult:
    """The outcome of setting one parameter (``rcl_interfaces/msg/SetParametersResult``)."""

    successful: bool
    reason: str = ""

    def __bool__(self) -> bool:
        return self.successful


def coerce_range(
    name: str, value_range: object, kind: ParameterType
) -> tuple[IntegerRange | None, FloatingPointRange | None]:
    """Turn ``range=`` (a range object or a ``(lo, hi)`` tuple) into descriptor fields."""
    if value_range is None:
        return None, None
    integer = kind in (ParameterType.INTEGER, ParameterType.INTEGER_ARRAY)
    floating = kind in (ParameterType.DOUBLE, ParameterType.DOUBLE_ARRAY)
    if isinstance(value_range, tuple) and len(value_range) in (2, 3):
        if integer:
            value_range = IntegerRange(*value_range)
        elif floating:
            value_range = FloatingPointRange(*value_range)
    if isinstance(value_range, IntegerRange) and integer:
        return value_range, None
    if isinstance(value_range, FloatingPointRange) and floating:
        return None, value_range
    if isinstance(value_range, IntegerRange | FloatingPointRange | tuple):
        raise ParameterError(
            f"parameter {name!r} of type {kind.name} cannot have range {value_range!r}: "
            "IntegerRange suits INTEGER parameters, FloatingPointRange DOUBLE ones"
        )
    raise ParameterError(
        f"parameter {name!r}: range must be IntegerRange, FloatingPointRange or (lo, hi), "
        f"not {type(value_range).__name__}"
    )


def range_violation(descriptor: ParameterDescriptor, value: StoredValue) -> str | None:
    """Why ``value`` is outside the descriptor's range (each element, for arrays), or None."""
    value_range: Range | None = descriptor.integer_range or descriptor.floating_point_range
    if value_range is None or value is None:
        return None
    items = value if isinstance(value, tuple) else (value,)
    for item in items:
        if isinstance(value_range, IntegerRange):
            outside = isinstance(item, int) and not value_range.contains(item)
        else:
            outside = isinstance(item, float) and not value_range.contains(item)
        if outside:
            return f"parameter {descriptor.name!r}: {item!r} is outside the range {value_range}"
    return None
