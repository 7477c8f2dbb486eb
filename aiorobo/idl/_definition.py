"""Concatenated ``ros2msg`` definitions, as rosbag2 and MCAP schemas hold them, both ways.

Layout (rosbag2's ``LocalMessageDefinitionSource``): the main type's text, then for each
dependency, depth first with each type's direct dependencies in name order, ``"\\n"``, a line
of 80 ``=``, a line ``MSG: pkg/Type`` and the dependency's own text.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Iterator, Mapping

from aiorobo._errors import InterfaceError

from ._derived import event_spec, message_text
from ._hashing import Lookup, Spec
from ._msg_parser import parse_message_lines
from ._names import display_name, split_canonical
from ._spec import FieldType, MessageSpec

__all__ = ["concatenate_definition", "parse_definition"]

DELIMITER = "=" * 80
_DELIMITER_LINE = re.compile(r"={10,}")
_HEADER = "std_msgs/msg/Header"
_EVENT_INFO = "service_msgs/msg/ServiceEventInfo"


def _getter(lookup: Lookup) -> Callable[[str], Spec]:
    return lookup.__getitem__ if isinstance(lookup, Mapping) else lookup


def _message(get: Callable[[str], Spec], name: str, needed_by: str | None) -> MessageSpec:
    try:
        spec: Spec | None = get(name)
    except InterfaceError:
        spec = None
    except LookupError:
        spec = None
    if not isinstance(spec, MessageSpec):
        what = "unknown type" if spec is None else "not a message type:"
        by = f" (needed by {needed_by})" if needed_by else ""
        raise InterfaceError(f"{what} {name}{by}")
    return spec


def _text(spec: MessageSpec) -> str:
    return spec.source if spec.source else message_text(spec)


def concatenate_definition(name: str, lookup: Lookup) -> str:
    """The full ``ros2msg`` definition of message ``name``: its text and every dependency's."""
    get = _getter(lookup)
    top = _message(get, name, None)
    chunks = [_text(top)]
    seen = {top.name}
    stack: list[tuple[MessageSpec, Iterator[tuple[str, str]]]] = [(top, _dependencies(top))]
    while stack:
        owner, pending = stack[-1]
        for shown, dependency in pending:
            if dependency in seen:
                continue
            seen.add(dependency)
            spec = _message(get, dependency, owner.name)
            chunks.append(f"\n{DELIMITER}\nMSG: {shown}\n{_text(spec)}")
            stack.append((spec, _dependencies(spec)))
            break
        else:
            stack.pop()
    return "".join(chunks)


def _dependencies(spec: MessageSpec) -> Iterator[tuple[str, str]]:
    return iter(sorted((display_name(n), n) for n in spec.nested_names()))


def _canonical(name: str, where: str, line: int | None) -> str:
    parts = name.split("/")
    if len(parts) == 2:
        name = f"{parts[0]}/msg/{parts[1]}"
    try:
        split_canonical(name)
    except InterfaceError as exc:
        raise InterfaceError(
            exc.reason, path=where, line=line, column=1 if line else None
        ) from None
    return name


def _sections(text: str) -> Iterator[tuple[int, list[str]]]:
    """Yield (index of the first line, lines) per section; the rosbag2 blank line is dropped."""
    lines = text.splitlines()
    start = 0
    for index, line in enumerate(lines):
        if _DELIMITER_LINE.fullmatch(line.strip()):
            chunk = lines[start:index]
            if chunk and chunk[-1] == "":
                chunk = chunk[:-1]
            yield start, chunk
            start = index + 1
    yield start, lines[start:]


def _remap_header(spec: MessageSpec, specs: Mapping[str, MessageSpec]) -> MessageSpec:
    """ROS 1 writers resolve a bare ``Header`` to std_msgs/Header; do so when only it exists."""
    fields = list(spec.fields)
    changed = False
    for index, f in enumerate(fields):
        base = f.type.base
        if base.endswith("/msg/Header") and base not in specs and _HEADER in specs:
            t = f.type
            new_type = FieldType(_HEADER, t.array, t.array_size, t.string_bound)
            fields[index] = dataclasses.replace(f, type=new_type)
            changed = True
    if not changed:
        return spec
    return MessageSpec(spec.name, tuple(fields), spec.constants, spec.source, spec.path)


def _event_parts(top: str, start: int, lines: list[str], where: str) -> list[MessageSpec]:
    """rosbag2 stores a service event's schema as the .srv text (request ``---`` response)."""
    separators = [i for i, line in enumerate(lines) if line == "---"]
    if len(separators) != 1:
        raise InterfaceError(
            "a service event definition needs exactly one '---' line",
            path=where,
            line=start + separators[1] + 1,
            column=1,
        )
    (sep,) = separators
    service = top[: -len("_Event")]
    parts = [
        parse_message_lines(
            chunk, f"{service}{suffix}", first_line=first, path=where, allow_qualified=True
        )
        for chunk, suffix, first in [
            (lines[:sep], "_Request", start + 1),
            (lines[sep + 1 :], "_Response", start + sep + 2),
        ]
    ]
    event = event_spec(service, parts[0].name, parts[1].name, where, start + sep + 1)
    return [event, *parts]


def _section_specs(
    index: int, start: int, lines: list[str], top: str, where: str
) -> list[MessageSpec]:
    if index == 0:
        type_name = top
        if top.endswith("_Event") and "/msg/" not in top and "---" in lines:
            return _event_parts(top, start, lines, where)
    else:
        while lines and not lines[0].strip():
            lines, start = lines[1:], start + 1
        header = lines[0].strip() if lines else ""
        if header.startswith("IDL:"):
            raise InterfaceError(
                "ros2idl sections are not supported", path=where, line=start + 1, column=1
            )
        if not header.startswith("MSG:"):
            raise InterfaceError(
                "expected 'MSG: pkg/Type' after the ==== line", path=where, line=start + 1, column=1
            )
        type_name = _canonical(header[4:].strip(), where, start + 1)
        lines, start = lines[1:], start + 1
    source = "".join(line + "\n" for line in lines)
    spec = parse_message_lines(
        lines, type_name, first_line=start + 1, source=source, path=where, allow_qualified=True
    )
    return [spec]


def parse_definition(name: str, text: str) -> dict[str, MessageSpec]:
    """Parse a concatenated ``ros2msg`` definition (rosbag2, MCAP, rosbags, ROS 1 style).

    Returns every type it defines by canonical name, ``name`` (``pkg/msg/Type`` or
    ``pkg/Type``) first. A ``pkg/srv/X_Event`` whose main text is the .srv text (as rosbag2
    records service events) gives the event, its request and its response. InterfaceError for
    malformed text or a type it does not define.
    """
    where = f"<definition of {name}>"
    if not isinstance(text, str):
        raise InterfaceError(f"definition text must be a str, not {type(text).__name__}")
    if not isinstance(name, str):
        raise InterfaceError(f"type name must be a str, not {type(name).__name__}")
    top = _canonical(name, where, None)
    specs: dict[str, MessageSpec] = {}
    for index, (start, lines) in enumerate(_sections(text)):
        for spec in _section_specs(index, start, lines, top, where):
            known = specs.get(spec.name)
            if known is not None and known != spec:
                raise InterfaceError(
                    f"{display_name(spec.name)} is defined twice",
                    path=where,
                    line=start + 1,
                    column=1,
                )
            specs[spec.name] = spec
    specs = {key: _remap_header(spec, specs) for key, spec in specs.items()}
    for spec in specs.values():
        for f in spec.fields:
            base = f.type.base
            if f.type.is_primitive or base in specs or (base == _EVENT_INFO and f.name == "info"):
                continue
            raise InterfaceError(
                f"the definition has no 'MSG: {display_name(base)}' section "
                f"(field {f.name!r} of {display_name(spec.name)})",
                path=where,
                line=f.line or None,
                column=f.column or None,
            )
    return specs
