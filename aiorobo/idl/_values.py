"""Parsing of default and constant values, with rosidl's rules and range checks.

Every function raises :class:`ValueTextError` (a plain ``ValueError`` carrying the offset of
the bad part inside the text); the line parser turns it into an ``InterfaceError`` with the
file position.
"""

from __future__ import annotations

import re
import struct

from ._spec import INT_RANGES as _INT_RANGES
from ._spec import ArrayKind, FieldType

__all__ = ["ValueTextError", "parse_default", "parse_primitive"]

_QUOTES = ('"', "'")
# More digits than any 64-bit value needs: refuse early rather than let int() grind.
_MAX_INT_TEXT = 80


class ValueTextError(ValueError):
    """A value text is invalid; ``offset`` is where, counted from the start of the text."""

    def __init__(self, message: str, offset: int = 0) -> None:
        super().__init__(message)
        self.offset = offset


def _parse_int(text: str, base_type: str) -> int:
    low, high = _INT_RANGES[base_type]
    what = f"{base_type} value must be an integer in [{low}, {high}], not {text!r}"
    if len(text) > _MAX_INT_TEXT:
        raise ValueTextError(what)
    try:
        value = int(text)
    except ValueError:
        try:
            value = int(text, 0)
        except ValueError:
            raise ValueTextError(what) from None
    if not low <= value <= high:
        raise ValueTextError(what)
    return value


def _parse_float(text: str, base_type: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueTextError(f"{base_type} value must be a number, not {text!r}") from None
    if base_type == "float32":
        try:
            struct.pack("<f", value)
        except OverflowError:
            raise ValueTextError(f"{text!r} is out of the float32 range") from None
    return value


def _unquote(text: str) -> str:
    """Strip one pair of outer quotes and unescape that quote, as rosidl does."""
    for quote in _QUOTES:
        if len(text) >= 2 and text[0] == quote and text[-1] == quote:
            inner = text[1:-1]
            stray = re.search(rf"(?<!\\){quote}", inner)
            if stray is not None:
                raise ValueTextError(
                    f"quote {quote} inside a {quote}-quoted string must be escaped",
                    stray.start() + 1,
                )
            return inner.replace("\\" + quote, quote)
    return text


def _check_string_bound(value: str, type_: FieldType) -> str:
    bound = type_.string_bound
    if bound is not None and len(value) > bound:
        raise ValueTextError(
            f"string {value!r} has {len(value)} characters; {type_.base}<={bound} allows {bound}"
        )
    return value


def parse_primitive(text: str, type_: FieldType) -> object:
    """Parse one scalar value of the primitive ``type_.base`` (bounded strings checked).

    Returns ``bool``, ``int``, ``float``, ``str``, or ``bytes`` of length 1 for ``byte``.
    """
    base = type_.base
    if base == "bool":
        lowered = text.lower()
        if lowered in ("true", "1"):
            return True
        if lowered in ("false", "0"):
            return False
        raise ValueTextError(f"bool value must be true/false/1/0, not {text!r}")
    if base in ("string", "wstring"):
        return _check_string_bound(_unquote(text), type_)
    if base in ("float32", "float64"):
        return _parse_float(text, base)
    value = _parse_int(text, base)
    return bytes((value,)) if base == "byte" else value


def _split_string_elements(body: str, start: int) -> list[tuple[str, int, bool]]:
    """Split the inside of a string-array default into (element, offset, quoted)."""
    elements: list[tuple[str, int, bool]] = []
    pos, end = 0, len(body)
    while True:
        while pos < end and body[pos] == " ":
            pos += 1
        if pos == end:
            if elements:
                raise ValueTextError("missing element after ','", start + pos)
            return elements
        first = body[pos]
        if first == ",":
            raise ValueTextError("unexpected ',' (empty element)", start + pos)
        if first in _QUOTES:
            close = pos + 1
            while close < end and not (body[close] == first and body[close - 1] != "\\"):
                close += 1
            if close >= end:
                raise ValueTextError(f"unterminated {first}-quoted string", start + pos)
            value = body[pos + 1 : close].replace("\\" + first, first)
            elements.append((value, start + pos, True))
            pos = close + 1
            while pos < end and body[pos] == " ":
                pos += 1
            if pos < end and body[pos] != ",":
                raise ValueTextError("expected ',' after a quoted string", start + pos)
        else:
            comma = body.find(",", pos)
            stop = end if comma == -1 else comma
            elements.append((body[pos:stop].strip(), start + pos, False))
            pos = stop
        if pos == end:
            return elements
        pos += 1  # the comma


def _split_elements(body: str, start: int) -> list[tuple[str, int, bool]]:
    if not body.strip():
        return []
    elements: list[tuple[str, int, bool]] = []
    offset = start
    for part in body.split(","):
        stripped = part.strip()
        elements.append((stripped, offset + len(part) - len(part.lstrip()), False))
        offset += len(part) + 1
    return elements


def parse_default(text: str, type_: FieldType) -> object:
    """Parse the default value of a primitive field: a scalar, or a tuple for an array."""
    if not type_.is_array:
        return parse_primitive(text, type_)
    if not (len(text) >= 2 and text[0] == "[" and text[-1] == "]"):
        raise ValueTextError(f"an array default must be written [a, b, ...], not {text!r}")
    body = text[1:-1]
    if type_.base in ("string", "wstring"):
        elements = _split_string_elements(body, 1)
    else:
        elements = _split_elements(body, 1)
    size = type_.array_size
    if type_.array is ArrayKind.FIXED and len(elements) != size:
        raise ValueTextError(f"{type_} needs exactly {size} elements, not {len(elements)}")
    if type_.array is ArrayKind.BOUNDED and size is not None and len(elements) > size:
        raise ValueTextError(f"{type_} allows at most {size} elements, not {len(elements)}")
    element_type = type_.element()
    values: list[object] = []
    for index, (element, offset, quoted) in enumerate(elements):
        try:
            if quoted:
                values.append(_check_string_bound(element, element_type))
            else:
                values.append(parse_primitive(element, element_type))
        except ValueTextError as exc:
            raise ValueTextError(f"element {index}: {exc}", offset) from None
    return tuple(values)
