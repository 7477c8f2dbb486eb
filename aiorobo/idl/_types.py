"""Parsing of a field's type text (``int32[<=3]``, ``string<=5[]``, ``geometry_msgs/Point[]``)."""

from __future__ import annotations

import re

from ._names import is_valid_package_name, is_valid_type_name
from ._spec import PRIMITIVE_TYPES, ArrayKind, FieldType
from ._values import ValueTextError

__all__ = ["parse_type"]

_POSITIVE = re.compile(r"[0-9]+")
_LEGACY = {"time": "builtin_interfaces/Time", "duration": "builtin_interfaces/Duration"}
_MAX_SIZE_DIGITS = 20


def _positive(text: str, what: str, offset: int) -> int:
    if len(text) > _MAX_SIZE_DIGITS or _POSITIVE.fullmatch(text) is None or int(text) <= 0:
        raise ValueTextError(f"{what} must be an integer > 0, not {text!r}", offset)
    return int(text)


def _parse_array_suffix(text: str) -> tuple[str, ArrayKind, int | None]:
    """Split ``T[...]`` into the element text, the array kind and the size."""
    if not text.endswith("]"):
        if "[" in text or "]" in text:
            raise ValueTextError(f"bad array syntax in {text!r}: expected T[N], T[<=N] or T[]")
        return text, ArrayKind.SCALAR, None
    open_at = text.rfind("[")
    if open_at == -1:
        raise ValueTextError(f"bad array syntax in {text!r}: ']' without '['")
    element, size_text = text[:open_at], text[open_at + 1 : -1]
    if "[" in element or "]" in element:
        raise ValueTextError(
            f"bad array syntax in {text!r}: multi-dimensional arrays are not supported"
        )
    if not element:
        raise ValueTextError(f"bad array syntax in {text!r}: missing element type")
    if size_text == "":
        return element, ArrayKind.UNBOUNDED, None
    if size_text.startswith("<="):
        size = _positive(size_text[2:], "the bound of an array", open_at + 3)
        return element, ArrayKind.BOUNDED, size
    return element, ArrayKind.FIXED, _positive(size_text, "the size of an array", open_at + 1)


def _parse_reference(text: str, package: str, allow_qualified: bool) -> str:
    """Resolve a message type reference to its canonical ``pkg/msg/Type`` name."""
    parts = text.split("/")
    if len(parts) == 1:
        if text[:1].islower() or not text[:1].isalpha():
            if text in _LEGACY:
                raise ValueTextError(
                    f"type {text!r} is ROS 1 only (rosidl cannot generate it); use {_LEGACY[text]}"
                )
            if re.fullmatch(r"[a-z][a-z0-9_]*", text):
                raise ValueTextError(f"unknown primitive type {text!r}")
            raise ValueTextError(f"invalid type {text!r}")
        ref_package, kind, short = package, "msg", text
    elif len(parts) == 2:
        ref_package, kind, short = parts[0], "msg", parts[1]
    elif len(parts) == 3 and allow_qualified:
        ref_package, kind, short = parts
        if kind not in ("msg", "srv", "action"):
            raise ValueTextError(f"invalid namespace {kind!r} in type {text!r}")
    elif len(parts) == 3:
        raise ValueTextError(
            f"type {text!r} has three parts; .msg files write pkg/Type ({parts[0]}/{parts[2]})"
        )
    else:
        raise ValueTextError(f"invalid type {text!r}")
    if not is_valid_package_name(ref_package):
        raise ValueTextError(f"invalid package name {ref_package!r} in type {text!r}")
    if not is_valid_type_name(short, derived=kind != "msg"):
        raise ValueTextError(
            f"invalid type name {short!r}: message names are CamelCase (start with A-Z, then "
            "letters and digits)"
        )
    return f"{ref_package}/{kind}/{short}"


def parse_type(text: str, package: str, *, allow_qualified: bool = False) -> FieldType:
    """Parse a field type; ``package`` resolves bare message names.

    ``allow_qualified`` also accepts three-part references (``pkg/srv/X_Request``), which
    message definitions (MCAP schemas) may contain but .msg files may not.
    """
    element, kind, size = _parse_array_suffix(text)
    bound: int | None = None
    if element in PRIMITIVE_TYPES:
        base = element
    elif element.startswith(("string<=", "wstring<=")):
        base, _, bound_text = element.partition("<=")
        bound = _positive(bound_text, f"the bound of {base}", len(base) + 2)
    elif "<" in element or "=" in element:
        raise ValueTextError(f"invalid type {element!r}: only string and wstring take a <=N bound")
    else:
        base = _parse_reference(element, package, allow_qualified)
    return FieldType(base, kind, size, bound)
