"""The line parser of .msg text (also each part of a .srv/.action file)."""

from __future__ import annotations

from collections.abc import Sequence

from aiorobo._errors import InterfaceError

from ._names import (
    is_valid_constant_name,
    is_valid_field_name,
    reserved_field_name,
    split_canonical,
)
from ._spec import PRIMITIVE_TYPES, Constant, Field, FieldType, MessageSpec
from ._types import parse_type
from ._values import ValueTextError, parse_default, parse_primitive

__all__ = ["parse_message", "parse_message_lines"]

_FIELD_NAME_RULE = (
    "field names start with a-z and hold only a-z, 0-9 and single underscores, not ending in '_'"
)
_CONSTANT_NAME_RULE = (
    "constant names start with A-Z and hold only A-Z, 0-9 and single underscores, not ending in '_'"
)


class _LineParser:
    """Parses the lines of one message; errors carry the file path, line and column."""

    def __init__(self, name: str, package: str, path: str | None, allow_qualified: bool) -> None:
        self.name = name
        self.package = package
        self.path = path
        self.allow_qualified = allow_qualified
        self.fields: list[Field] = []
        self.constants: list[Constant] = []
        self.seen: dict[str, int] = {}

    def error(self, message: str, line: int, column: int) -> InterfaceError:
        return InterfaceError(message, path=self.path, line=line, column=column)

    def parse_line(self, raw: str, line: int) -> None:
        text = raw.replace("\t", " ")
        hash_at = text.find("#")
        if hash_at >= 0:
            text = text[:hash_at]
        text = text.rstrip()
        stripped = text.lstrip(" ")
        if not stripped:
            return
        type_col = len(text) - len(stripped) + 1
        type_text, _, rest = stripped.partition(" ")
        body = rest.lstrip(" ")
        if not body:
            raise self.error(f"expected 'TYPE NAME' but found only {type_text!r}", line, type_col)
        body_col = type_col + len(type_text) + 1 + len(rest) - len(body)
        equals = body.find("=")
        if equals == -1:
            self.parse_field(type_text, type_col, body, body_col, line)
        else:
            self.parse_constant(type_text, type_col, body, body_col, equals, line)

    def check_unique(self, name: str, kind: str, line: int, column: int) -> None:
        if name in self.seen:
            raise self.error(
                f"duplicate {kind} name {name!r} (first defined on line {self.seen[name]})",
                line,
                column,
            )
        self.seen[name] = line

    def parse_field(
        self, type_text: str, type_col: int, body: str, name_col: int, line: int
    ) -> None:
        name, _, after = body.partition(" ")
        default_text = after.lstrip(" ")
        default_col = name_col + len(name) + 1 + len(after) - len(default_text)
        try:
            field_type = parse_type(type_text, self.package, allow_qualified=self.allow_qualified)
        except ValueTextError as exc:
            raise self.error(str(exc), line, type_col + exc.offset) from None
        if not is_valid_field_name(name):
            raise self.error(f"invalid field name {name!r}: {_FIELD_NAME_RULE}", line, name_col)
        reserved = reserved_field_name(name)
        if reserved is not None:
            raise self.error(f"invalid field name: {reserved}", line, name_col)
        self.check_unique(name, "field", line, name_col)
        default: object | None = None
        if default_text:
            if not field_type.is_primitive:
                raise self.error(
                    f"field {name!r} has a message type ({type_text}); "
                    "nested fields cannot have default values",
                    line,
                    default_col,
                )
            try:
                default = parse_default(default_text, field_type)
            except ValueTextError as exc:
                raise self.error(
                    f"bad default for field {name!r}: {exc}", line, default_col + exc.offset
                ) from None
        self.fields.append(Field(name, field_type, default, default_text, line, type_col))

    def parse_constant(
        self, type_text: str, type_col: int, body: str, name_col: int, equals: int, line: int
    ) -> None:
        name = body[:equals].rstrip(" ")
        after = body[equals + 1 :]
        value_text = after.lstrip(" ")
        value_col = name_col + equals + 1 + len(after) - len(value_text)
        if type_text not in PRIMITIVE_TYPES:
            raise self.error(
                f"constant {name!r} has type {type_text!r}; constants take a plain primitive "
                "type (no arrays, bounded strings or messages)",
                line,
                type_col,
            )
        if not is_valid_constant_name(name):
            hint = ""
            if is_valid_field_name(name.partition(" ")[0]):
                hint = " (a '=' anywhere after the type makes the line a constant)"
            raise self.error(
                f"invalid constant name {name!r}: {_CONSTANT_NAME_RULE}{hint}", line, name_col
            )
        self.check_unique(name, "constant", line, name_col)
        try:
            value = parse_primitive(value_text, FieldType(type_text))
        except ValueTextError as exc:
            raise self.error(
                f"bad value for constant {name!r}: {exc}", line, value_col + exc.offset
            ) from None
        self.constants.append(Constant(name, type_text, value, value_text))


def parse_message_lines(
    lines: Sequence[str],
    name: str,
    *,
    first_line: int = 1,
    source: str | None = None,
    path: str | None = None,
    allow_qualified: bool = False,
) -> MessageSpec:
    """Parse message lines (``first_line`` is the line number of ``lines[0]`` in the file).

    ``name`` must be canonical and already checked; ``source`` defaults to the joined lines.
    """
    parser = _LineParser(name, name.split("/", 1)[0], path, allow_qualified)
    for index, raw in enumerate(lines):
        parser.parse_line(raw, first_line + index)
    if source is None:
        source = "".join(line + "\n" for line in lines)
    return MessageSpec(name, tuple(parser.fields), tuple(parser.constants), source, path)


def parse_message(text: str, name: str, *, path: str | None = None) -> MessageSpec:
    """Parse .msg text into the :class:`MessageSpec` of ``name`` (``"pkg/msg/Name"``).

    Raises :class:`~aiorobo.InterfaceError` naming path, line and column of the first problem.
    """
    if not isinstance(text, str):
        raise InterfaceError(f"interface text must be a str, not {type(text).__name__}", path=path)
    split_canonical(name, path=path)
    return parse_message_lines(text.splitlines(), name, source=text, path=path)
