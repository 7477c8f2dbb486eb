"""Field types of generated messages: range-checked scalars, bounded strings and numpy arrays.

Each public name here is either an ``Annotated`` alias (``Int32``, ``Float32``, ``Byte``...) or a
factory of ``Annotated`` metadata (:func:`array_of`, :func:`bounded_str`, :func:`bounded_wstr`).
The metadata objects carry their own pydantic core schema, so validation stays in pydantic-core
wherever it can: Python code runs only for numpy input, ``byte`` scalars, float32 values outside
the fast path and non-ASCII text in bounded strings.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Final

import numpy as np
from pydantic import GetCoreSchemaHandler, GetJsonSchemaHandler, StringConstraints
from pydantic_core import PydanticCustomError, core_schema

from aiorobo.idl._spec import INT_RANGES as _INT_RANGES

if TYPE_CHECKING:
    from pydantic.json_schema import JsonSchemaValue

__all__ = [
    "DTYPES",
    "FLOAT32_MAX",
    "INT_RANGES",
    "ArrayOf",
    "Bool",
    "BoundedText",
    "Byte",
    "Char",
    "Float32",
    "Float64",
    "Int8",
    "Int16",
    "Int32",
    "Int64",
    "ScalarOf",
    "Str",
    "UInt8",
    "UInt16",
    "UInt32",
    "UInt64",
    "array_default",
    "array_of",
    "bounded_str",
    "bounded_wstr",
]

#: Largest finite float32 value.
FLOAT32_MAX: Final = float(np.finfo(np.float32).max)

#: Inclusive value ranges of the integer primitives (shared with the parser).
INT_RANGES: Final = _INT_RANGES

#: numpy dtype of each primitive that becomes a numpy array element.
DTYPES: Final[dict[str, np.dtype[Any]]] = {
    "bool": np.dtype(np.bool_),
    "byte": np.dtype(np.uint8),
    "char": np.dtype(np.uint8),
    "int8": np.dtype(np.int8),
    "uint8": np.dtype(np.uint8),
    "int16": np.dtype(np.int16),
    "uint16": np.dtype(np.uint16),
    "int32": np.dtype(np.int32),
    "uint32": np.dtype(np.uint32),
    "int64": np.dtype(np.int64),
    "uint64": np.dtype(np.uint64),
    "float32": np.dtype(np.float32),
    "float64": np.dtype(np.float64),
}


def _error(kind: str, message: str) -> PydanticCustomError:
    return PydanticCustomError(kind, message)


@dataclass(frozen=True, slots=True)
class ScalarOf:
    """``Annotated`` metadata for one primitive scalar (``ScalarOf("int32")``).

    Plain Python values of the right type are validated in pydantic-core (strict mode: no
    strings, no bools for numbers); numpy scalars fall back to a small Python check.
    """

    primitive: str

    def __get_pydantic_core_schema__(
        self, source: Any, handler: GetCoreSchemaHandler
    ) -> core_schema.CoreSchema:
        p = self.primitive
        if p == "byte":
            return core_schema.no_info_plain_validator_function(
                _validate_byte,
                serialization=core_schema.plain_serializer_function_ser_schema(
                    _serialize_byte, when_used="json"
                ),
                json_schema_input_schema=core_schema.int_schema(ge=0, le=255),
            )
        if p == "bool":
            fast: core_schema.CoreSchema = core_schema.bool_schema(strict=True)
            slow: Callable[[Any], Any] = _validate_numpy_bool
            message = "expected a bool"
        elif p in INT_RANGES:
            lo, hi = INT_RANGES[p]
            fast = core_schema.int_schema(strict=True, ge=lo, le=hi)
            slow = _int_fallback(lo, hi)
            message = f"expected an integer in [{lo}, {hi}] ({p})"
        elif p == "float32":
            fast = core_schema.float_schema(strict=True, ge=-FLOAT32_MAX, le=FLOAT32_MAX)
            slow = _validate_float32
            message = "expected a float32 (finite values within +-3.4028235e38, or inf/nan)"
        else:
            fast = core_schema.float_schema(strict=True)
            slow = _validate_float64
            message = "expected a float"
        return core_schema.union_schema(
            [
                fast,
                core_schema.no_info_plain_validator_function(slow, json_schema_input_schema=fast),
            ],
            mode="left_to_right",
            custom_error_type="ros_value",
            custom_error_message=message,
        )


def _validate_byte(value: Any) -> bytes:
    if type(value) is bytes and len(value) == 1:
        return value
    if isinstance(value, bytes | bytearray) and len(value) == 1:
        return bytes(value)
    if isinstance(value, int | np.integer) and not isinstance(value, bool) and 0 <= value <= 255:
        return bytes((int(value),))
    raise _error("ros_value", "expected a byte: bytes of length 1 or an integer in [0, 255]")


def _serialize_byte(value: bytes) -> int:
    return value[0]


def _validate_numpy_bool(value: Any) -> bool:
    if isinstance(value, np.bool_):
        return bool(value)
    raise _error("ros_value", "expected a bool")


def _int_fallback(lo: int, hi: int) -> Callable[[Any], int]:
    def validate(value: Any) -> int:
        if isinstance(value, np.integer) and lo <= int(value) <= hi:
            return int(value)
        raise _error("ros_value", "bad integer")

    return validate


def _validate_float64(value: Any) -> float:
    if isinstance(value, np.floating | np.integer):
        return float(value)
    raise _error("ros_value", "bad float")


def _validate_float32(value: Any) -> float:
    if isinstance(value, float | int | np.floating | np.integer) and not isinstance(value, bool):
        f = float(value)
        if not math.isfinite(f) or -FLOAT32_MAX <= f <= FLOAT32_MAX:
            return f
    raise _error("ros_value", "bad float32")


Bool = Annotated[bool, ScalarOf("bool")]
Byte = Annotated[bytes, ScalarOf("byte")]
Char = Annotated[int, ScalarOf("char")]
Int8 = Annotated[int, ScalarOf("int8")]
UInt8 = Annotated[int, ScalarOf("uint8")]
Int16 = Annotated[int, ScalarOf("int16")]
UInt16 = Annotated[int, ScalarOf("uint16")]
Int32 = Annotated[int, ScalarOf("int32")]
UInt32 = Annotated[int, ScalarOf("uint32")]
Int64 = Annotated[int, ScalarOf("int64")]
UInt64 = Annotated[int, ScalarOf("uint64")]
Float32 = Annotated[float, ScalarOf("float32")]
Float64 = Annotated[float, ScalarOf("float64")]
Str = Annotated[str, StringConstraints(strict=True)]


@dataclass(frozen=True, slots=True)
class BoundedText:
    """``Annotated`` metadata for ``string<=N`` / ``wstring<=N``: a str whose size *on the
    wire* is at most ``bound``, counted as ROS 2's C and C++ code counts it: UTF-8 bytes for
    ``string`` (``"é"`` is 2), UTF-16 code units for ``wstring`` (``"😀"`` is 2).

    (rclpy counts characters; a C++ node would refuse what that lets through.)
    """

    bound: int
    wide: bool = False

    def __get_pydantic_core_schema__(
        self, source: Any, handler: GetCoreSchemaHandler
    ) -> core_schema.CoreSchema:
        # Characters never outnumber bytes or code units: the char bound is a cheap first check.
        inner = core_schema.str_schema(strict=True, max_length=self.bound)
        return core_schema.no_info_after_validator_function(_text_bound(self), inner)


def _text_bound(meta: BoundedText) -> Callable[[str], str]:
    bound, wide = meta.bound, meta.wide
    unit = "UTF-16 code units" if wide else "UTF-8 bytes"

    def validate(value: str) -> str:
        if value.isascii():
            return value
        if wide:
            size = len(value.encode("utf-16-le", "surrogatepass")) // 2
        else:
            size = len(value.encode("utf-8", "surrogatepass"))
        if size > bound:
            raise _error(
                "ros_bound",
                f"the string is {size} {unit} on the wire; the bound is {bound}",
            )
        return value

    return validate


def bounded_str(bound: int) -> BoundedText:
    """Metadata for ``string<=N``: at most ``bound`` UTF-8 bytes."""
    return BoundedText(bound)


def bounded_wstr(bound: int) -> BoundedText:
    """Metadata for ``wstring<=N``: at most ``bound`` UTF-16 code units."""
    return BoundedText(bound, wide=True)


@dataclass(frozen=True, slots=True)
class ArrayOf:
    """``Annotated`` metadata for a numeric/bool/byte/char array field: a 1-D numpy array.

    ``fixed`` is N for ``T[N]``; ``bound`` is N for ``T[<=N]``. Input may be an ndarray (kept
    as is when its dtype matches: no copy), a list, a tuple, or bytes (for 8-bit elements).
    """

    primitive: str
    fixed: int | None = None
    bound: int | None = None

    @property
    def dtype(self) -> np.dtype[Any]:
        """The numpy dtype of the elements."""
        return DTYPES[self.primitive]

    def __get_pydantic_core_schema__(
        self, source: Any, handler: GetCoreSchemaHandler
    ) -> core_schema.CoreSchema:
        return core_schema.no_info_plain_validator_function(
            _array_validator(self),
            serialization=core_schema.plain_serializer_function_ser_schema(_array_to_list),
        )

    def __get_pydantic_json_schema__(
        self, schema: core_schema.CoreSchema, handler: GetJsonSchemaHandler
    ) -> JsonSchemaValue:
        items: dict[str, Any]
        if self.primitive == "bool":
            items = {"type": "boolean"}
        elif self.primitive in INT_RANGES:
            lo, hi = INT_RANGES[self.primitive]
            items = {"type": "integer", "minimum": lo, "maximum": hi}
        else:
            items = {"type": "number"}
        result: dict[str, Any] = {"type": "array", "items": items}
        if self.fixed is not None:
            result["minItems"] = result["maxItems"] = self.fixed
        elif self.bound is not None:
            result["maxItems"] = self.bound
        return result


def _array_to_list(value: np.ndarray[Any, Any]) -> list[Any]:
    result: list[Any] = value.tolist()
    return result


def _array_validator(meta: ArrayOf) -> Callable[[Any], np.ndarray[Any, Any]]:
    dtype = meta.dtype
    fixed, bound = meta.fixed, meta.bound
    lo, hi = INT_RANGES.get(meta.primitive, (0, 0))

    def validate(value: Any) -> np.ndarray[Any, Any]:
        if type(value) is np.ndarray and value.dtype == dtype:
            array = value
        elif isinstance(value, np.ndarray):
            array = _convert_array(value, dtype, lo, hi)
        elif isinstance(value, bytes | bytearray | memoryview) and dtype.itemsize == 1:
            array = np.frombuffer(value, dtype=np.uint8).astype(dtype)
        elif isinstance(value, list | tuple):
            array = _convert_sequence(value, dtype, lo, hi)
        else:
            raise _error(
                "ros_array",
                f"expected a 1-D array of {meta.primitive}: a numpy array, list or tuple,"
                f" got {type(value).__name__}",
            )
        if array.ndim != 1:
            raise _error("ros_array", f"expected a 1-D array, got shape {array.shape}")
        n = array.shape[0]
        if fixed is not None and n != fixed:
            raise _error("ros_array", f"expected exactly {fixed} elements, got {n}")
        if bound is not None and n > bound:
            raise _error("ros_array", f"expected at most {bound} elements, got {n}")
        return array

    return validate


def _convert_array(
    value: np.ndarray[Any, Any], dtype: np.dtype[Any], lo: int, hi: int
) -> np.ndarray[Any, Any]:
    """An ndarray of another dtype: convert when no value changes (safe cast or range-checked)."""
    if np.can_cast(value.dtype, dtype, casting="safe"):
        return value.astype(dtype)
    return _checked_cast(value, dtype, lo, hi)


def _convert_sequence(
    value: list[Any] | tuple[Any, ...], dtype: np.dtype[Any], lo: int, hi: int
) -> np.ndarray[Any, Any]:
    if dtype.kind == "f":
        try:
            return _checked_cast(np.asarray(value, dtype=np.float64), dtype, lo, hi)
        except (TypeError, ValueError):
            raise _error("ros_array", f"expected numbers for a {dtype} array") from None
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        raise _error("ros_array", f"expected a flat sequence of {dtype} values") from None
    if raw.size == 0:
        return np.empty(0, dtype=dtype)
    if dtype.kind in "iu" and raw.dtype.kind in "fO" and raw.ndim == 1:
        # numpy guesses float64 (or object) for ints that no one integer dtype holds, such
        # as uint64 values on both sides of 2**63: build the array with the field's dtype.
        return _ints_as(value, dtype, lo, hi)
    return _checked_cast(raw, dtype, lo, hi)


def _ints_as(
    value: list[Any] | tuple[Any, ...], dtype: np.dtype[Any], lo: int, hi: int
) -> np.ndarray[Any, Any]:
    if not all(
        (type(v) is int or isinstance(v, np.integer)) and not isinstance(v, bool) for v in value
    ):
        raise _error("ros_array", f"expected integers for a {dtype} array")
    if not (lo <= min(value) and max(value) <= hi):
        raise _error("ros_array", f"a value is out of range [{lo}, {hi}] for {dtype}")
    return np.array(value, dtype=dtype)


def _checked_cast(
    raw: np.ndarray[Any, Any], dtype: np.dtype[Any], lo: int, hi: int
) -> np.ndarray[Any, Any]:
    target = dtype.kind
    source = raw.dtype.kind
    if target == "b":
        if source == "b":
            return raw.astype(dtype, copy=False)
        raise _error("ros_array", f"expected bools, got {raw.dtype} values")
    if target == "f":
        if source not in "biuf":
            raise _error("ros_array", f"expected numbers, got {raw.dtype} values")
        out = raw.astype(dtype, copy=False)
        if dtype.itemsize == 4 and raw.size:
            finite = np.isfinite(raw)
            if not np.array_equal(finite, np.isfinite(out)):
                raise _error(
                    "ros_array", f"a value is out of range for float32 (max {FLOAT32_MAX})"
                )
        return out
    # integer target
    if source == "O":
        if not all(type(v) is int or isinstance(v, np.integer) for v in raw.flat):
            raise _error("ros_array", f"expected integers for a {dtype} array")
        if raw.size and not (lo <= min(raw.flat) and max(raw.flat) <= hi):
            raise _error("ros_array", f"a value is out of range [{lo}, {hi}] for {dtype}")
        return raw.astype(dtype, copy=False)
    if source not in "iu":
        raise _error("ros_array", f"expected integers for a {dtype} array, got {raw.dtype} values")
    if raw.size and (int(raw.min()) < lo or int(raw.max()) > hi):
        raise _error("ros_array", f"a value is out of range [{lo}, {hi}] for {dtype}")
    return raw.astype(dtype, copy=False)


def array_of(primitive: str, *, fixed: int | None = None, bound: int | None = None) -> ArrayOf:
    """The ``Annotated`` metadata of an array field of ``primitive`` elements."""
    return ArrayOf(primitive, fixed=fixed, bound=bound)


def array_default(
    primitive: str, values: tuple[Any, ...] | None = None, *, fixed: int | None = None
) -> Callable[[], np.ndarray[Any, Any]]:
    """A default factory: the given values, zeros for a fixed array, else an empty array."""
    dtype = DTYPES[primitive]
    if values is not None:
        data = [v[0] if isinstance(v, bytes) else v for v in values]
        template = np.array(data, dtype=dtype)
    elif fixed is not None:
        template = np.zeros(fixed, dtype=dtype)
    else:
        template = np.empty(0, dtype=dtype)

    def factory() -> np.ndarray[Any, Any]:
        return template.copy()

    return factory
