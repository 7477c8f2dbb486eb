"""Parsing of default and constant values, with rosidl's rules and range checks.

Every function raises :class:`ValueTextError` (a plain ``ValueError`` carrying the offset of
the bad part inside the text); the line parser turns it into an ``InterfaceError`` with the
file position.
"""

from __future__ import annotations

import re
import struct

from ._ros_strings import array_default_values, scalar_string
from ._spec import INT_RANGES as _INT_RANGES
from ._spec import ArrayKind, FieldType
from ._text_error import ValueTextError

__all__ = ["ValueTextError", "parse_default", "parse_primitive"]

_QUOTES = ('"', "'")
# More digits than any 64-bit value needs: refuse early rather than let int() grind.
_MAX_INT_TEXT = 80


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
    """rosidl's check (characters of the text as written), then the wire's (UTF-8 bytes for
    string, UTF-16 code units for wstring, of the decoded value)."""
    bound = type_.string_bound
    if bound is None:
        return value
    if len(value) > bound:
        raise ValueTextError(
            f"string {value!r} has {len(value)} characters; {type_.base}<={bound} allows {bound}"
        )
    return value


def _check_wire_bound(value: str, type_: FieldType) -> str:
    bound = type_.string_bound
    if bound is None:
        return value
    if type_.base == "string":
        size, unit = len(value.encode("utf-8", "surrogatepass")), "UTF-8 bytes"
    else:
        size, unit = len(value.encode("utf-16-le", "surrogatepass")) // 2, "UTF-16 code units"
    if size > bound:
        raise ValueTextError(
            f"string {value!r} is {size} {unit} on the wire; {type_.base}<={bound} allows {bound}"
        )
    return value


def _msg_string(text: str, type_: FieldType) -> str:
    """The .msg-level value of a string: outer quotes stripped, the bound checked."""
    return _check_string_bound(_unquote(text), type_)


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
        return _check_wire_bound(scalar_string(_msg_string(text, type_)), type_)
    if base in ("float32", "float64"):
        return _parse_float(text, base)
    value = _parse_int(text, base)
    return bytes((value,)) if base == "byte" else value


def _end_quote(text: str, quote: str) -> int:
    """Where rosidl's scan finds the closing quote of ``text`` (which starts with ``quote``).

    Returns ``i`` such that the quoted value is ``text[1 : i + 1]``, or -1. This follows
    rosidl_adapter exactly, including how it skips escaped quotes.
    """
    final = 0
    while text:
        found = text[1:].find(quote)
        if found == -1:
            return -1
        if text[found : found + 2] != "\\" + quote:
            return final + found
        text = text[found + 2 :]
        final = found + 2
    return -1


def _split_string_elements(body: str) -> list[tuple[str, int]]:
    """Split the inside of a string-array default as rosidl_adapter does (its quirks too:
    a trailing ',' is ignored; text right after a closing quote starts the next element).

    Returns (element, offset in ``body``) pairs.
    """
    values: list[tuple[str, int]] = []
    rest = body
    while rest:
        rest = rest.lstrip(" ")
        if not rest:
            raise ValueTextError(
                "blank space after the last ',' (rosidl refuses it)", len(body) + 1
            )
        offset = len(body) - len(rest)
        if rest[0] == ",":
            raise ValueTextError("unexpected ',' (empty element)", offset + 1)
        quoted = False
        for quote in _QUOTES:
            if rest.startswith(quote):
                quoted = True
                end = _end_quote(rest, quote)
                if end == -1:
                    raise ValueTextError(
                        f"unterminated {quote}-quoted string", len(body) - len(rest) + 1
                    )
                start = len(body) - len(rest)
                values.append((rest[1 : end + 1].replace("\\" + quote, quote), start))
                rest = rest[end + 2 :]
        if not quoted:
            comma = rest.find(",")
            values.append((rest if comma == -1 else rest[:comma], offset))
            rest = "" if comma == -1 else rest[comma:]
        rest = rest.lstrip(" ")
        if rest.startswith(","):
            rest = rest[1:]
    return values


def _split_elements(body: str) -> list[tuple[str, int]]:
    """Split at every ',' as rosidl_adapter does (so ``[1, 2,]`` has an empty third element)."""
    elements: list[tuple[str, int]] = []
    offset = 0
    for part in body.split(",") if body else []:
        elements.append((part, offset + len(part) - len(part.lstrip())))
        offset += len(part) + 1
    return elements


def _byte_as_int(value: object) -> object:
    return value[0] if isinstance(value, bytes) else value


def parse_default(text: str, type_: FieldType) -> object:
    """Parse the default value of a primitive field: a scalar, or a tuple for an array."""
    if not type_.is_array:
        return parse_primitive(text, type_)
    if not (len(text) >= 2 and text[0] == "[" and text[-1] == "]"):
        raise ValueTextError(f"an array default must be written [a, b, ...], not {text!r}")
    body = text[1:-1]
    is_string = type_.base in ("string", "wstring")
    elements = _split_string_elements(body) if is_string else _split_elements(body)
    size = type_.array_size
    if type_.array is ArrayKind.FIXED and len(elements) != size:
        raise ValueTextError(f"{type_} needs exactly {size} elements, not {len(elements)}")
    if type_.array is ArrayKind.BOUNDED and size is not None and len(elements) > size:
        raise ValueTextError(f"{type_} allows at most {size} elements, not {len(elements)}")
    element_type = type_.element()
    values: list[object] = []
    for index, (element, offset) in enumerate(elements):
        try:
            if is_string:
                values.append(_msg_string(element.strip(), element_type))
            else:
                values.append(parse_primitive(element.strip(), element_type))
        except ValueTextError as exc:
            raise ValueTextError(f"element {index}: {exc}", 1 + offset) from None
    # What the generators see: the values' repr through the .idl file, evaluated.
    seen = array_default_values(tuple(_byte_as_int(v) for v in values))
    if not is_string:
        return tuple(values)
    for index, value in enumerate(seen):
        try:
            _check_wire_bound(str(value), element_type)
        except ValueTextError as exc:
            raise ValueTextError(f"element {index}: {exc}", 1) from None
    return tuple(str(v) for v in seen)
