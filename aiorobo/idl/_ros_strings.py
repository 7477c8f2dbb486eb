"""String values (defaults and constants) decoded exactly as ROS 2's toolchain decodes them.

ROS 2 never reads a .msg value directly: ``rosidl_adapter`` writes each .msg file as an .idl
file and ``rosidl_parser`` reads that. A string's escapes are decoded on the way, twice:

- **scalar strings** (``string s "a\\tb"``, ``string S="..."``): the adapter decodes the text
  with Python's ``unicode_escape`` codec, escapes ``"`` and writes the result into the .idl
  file (Latin-1); the parser reads the file (UTF-8, universal newlines), ends the literal at
  the first ``"`` not escaped by an odd run of backslashes, decodes the IDL escapes
  (``\\n \\t \\v \\b \\r \\f \\a \\\\ \\? \\' \\" \\ooo \\xhh``) and then drops a backslash
  in front of ``"`` or ``\\``;
- **array defaults** (``string[] s ["a\\nb"]``, and numbers): the adapter writes
  ``repr(tuple(values))`` as an escaped IDL string; the parser decodes it as above and the
  generators evaluate it as a Python literal.

Whatever fails on that way (a truncated ``\\x4``, a line break inside the .idl literal, a
character outside Latin-1, bytes that are not UTF-8 once written, an unparsable literal) makes
ROS 2 refuse the file, so it raises :class:`ValueTextError` here too.
"""

from __future__ import annotations

import ast
import codecs
import re
import warnings

from ._text_error import ValueTextError

__all__ = ["array_default_values", "scalar_string"]

#: IDL 4.2 table 7-9, as rosidl_parser matches it (no \u: the adapter writes narrow literals).
_IDL_ESCAPE = re.compile(r"\\[ntvbrfa\\?'\"]|\\[0-7]{1,3}|\\x[0-9a-fA-F]{1,2}")
_REFUSED = "ROS 2 refuses it (the generated .idl file does not parse)"


def _python_unescape(raw: bytes) -> str:
    with warnings.catch_warnings():  # unknown escapes (\q) are kept, with a warning
        warnings.simplefilter("ignore")
        return codecs.decode(raw, "unicode_escape")


def _decode_idl_escape(match: re.Match[str]) -> str:
    try:
        return _python_unescape(match.group(0).encode("ascii"))
    except UnicodeDecodeError:
        raise ValueTextError(f"escape {match.group(0)!r} in the .idl literal: {_REFUSED}") from None


def _odd_backslashes_before(text: str, index: int) -> bool:
    run = 0
    while index - run > 0 and text[index - run - 1] == "\\":
        run += 1
    return run % 2 == 1


def _through_idl_file(body: str) -> str:
    """The value of the .idl string literal ``"body"`` as rosidl_parser reads it back."""
    try:
        text = body.encode("latin-1").decode("utf-8")
    except UnicodeEncodeError as exc:
        char = body[exc.start]
        raise ValueTextError(
            f"character {char!r} (after escapes) cannot be written to the Latin-1 .idl file: "
            f"{_REFUSED}"
        ) from None
    except UnicodeDecodeError:
        raise ValueTextError(
            f"after escapes the value is not UTF-8 once written to the .idl file: {_REFUSED}"
        ) from None
    if "\n" in text or "\r" in text:
        raise ValueTextError(f"a line break (after escapes) ends the .idl literal: {_REFUSED}")
    for index, char in enumerate(text):
        if char == '"' and not _odd_backslashes_before(text, index):
            raise ValueTextError(
                f"an unescaped '\"' (after escapes) ends the .idl literal: {_REFUSED}"
            )
    if _odd_backslashes_before(text, len(text)):
        raise ValueTextError(
            f"a trailing backslash (after escapes) escapes the closing quote: {_REFUSED}"
        )
    value = _IDL_ESCAPE.sub(_decode_idl_escape, text)
    out: list[str] = []
    i = 0
    while i < len(value):
        if value[i] == "\\" and i + 1 < len(value) and value[i + 1] in '"\\':
            i += 1
        out.append(value[i])
        i += 1
    return "".join(out)


def scalar_string(value: str) -> str:
    """The decoded value of a scalar string default or constant (outer quotes already gone)."""
    try:
        decoded = _python_unescape(value.encode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ValueTextError(f"bad escape in {value!r} ({exc.reason}): {_REFUSED}") from None
    return _through_idl_file(decoded.replace('"', '\\"'))


def array_default_values(values: tuple[object, ...]) -> tuple[object, ...]:
    """An array default as the generators see it: ``repr`` through the .idl file, evaluated."""
    text = repr(values).replace("\\", "\\\\").replace('"', '\\"')
    literal = _through_idl_file(text)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = ast.literal_eval(literal)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        raise ValueTextError(
            f"the array default {literal} is not a Python literal: {_REFUSED}"
        ) from None
    return tuple(result)
