""".srv and .action files: splitting at ``---`` and synthesizing the derived types."""

from __future__ import annotations

import dataclasses

from aiorobo._errors import InterfaceError

from ._msg_parser import parse_message_lines
from ._names import split_canonical
from ._spec import ActionSpec, ArrayKind, Constant, Field, FieldType, MessageSpec, ServiceSpec

__all__ = ["event_spec", "message_text", "parse_action", "parse_service"]

_SEPARATOR = "---"
_UUID = "unique_identifier_msgs/msg/UUID"
_TIME = "builtin_interfaces/msg/Time"
_EVENT_INFO = "service_msgs/msg/ServiceEventInfo"


def _value_text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, bytes) and len(value) == 1:
        return str(value[0])
    return str(value)


def _constant_text(constant: Constant) -> str:
    text = constant.value_text or _value_text(constant.value)
    return f"{constant.type} {constant.name}={text}"


def message_text(spec: MessageSpec) -> str:
    """Equivalent .msg text of a spec (constants first, then fields; no comments).

    Types of the srv and action namespaces are written with all three parts.
    """
    lines = [_constant_text(c) for c in spec.constants]
    for f in spec.fields:
        line = f"{f.type} {f.name}"
        if f.default_text:
            line += f" {f.default_text}"
        lines.append(line)
    return "".join(line + "\n" for line in lines)


def _synthesize(
    name: str, fields: list[tuple[str, FieldType]], path: str | None, line: int
) -> MessageSpec:
    """A derived message; its fields point at ``line`` so resolve errors name the file."""
    spec = MessageSpec(name, tuple(Field(n, t, line=line, column=1) for n, t in fields), path=path)
    return dataclasses.replace(spec, source=message_text(spec))


def event_spec(
    service: str, request: str, response: str, path: str | None, line: int
) -> MessageSpec:
    """The implicit ``<service>_Event`` message of a service (Iron and later)."""
    fields = [
        ("info", FieldType(_EVENT_INFO)),
        ("request", FieldType(request, ArrayKind.BOUNDED, 1)),
        ("response", FieldType(response, ArrayKind.BOUNDED, 1)),
    ]
    return _synthesize(f"{service}_Event", fields, path, line)


def _split(text: str, name: str, parts: int, path: str | None) -> tuple[list[str], list[int]]:
    if not isinstance(text, str):
        raise InterfaceError(f"interface text must be a str, not {type(text).__name__}", path=path)
    lines = text.splitlines()
    separators = [i for i, line in enumerate(lines) if line == _SEPARATOR]
    if len(separators) != parts - 1:
        kind = "a .srv file" if parts == 2 else "an .action file"
        where = len(lines) if len(separators) < parts - 1 else separators[parts - 1] + 1
        found = ", ".join(str(i + 1) for i in separators) or "none"
        raise InterfaceError(
            f"{kind} needs exactly {parts - 1} line(s) '---' (found: {found}) in {name}",
            path=path,
            line=max(where, 1),
            column=1,
        )
    return lines, separators


def _part(lines: list[str], start: int, stop: int, name: str, path: str | None) -> MessageSpec:
    chunk = lines[start:stop]
    return parse_message_lines(chunk, name, first_line=start + 1, path=path)


def _service_from_parts(
    name: str,
    request: MessageSpec,
    response: MessageSpec,
    source: str,
    path: str | None,
    line: int,
) -> ServiceSpec:
    event = event_spec(name, request.name, response.name, path, line)
    return ServiceSpec(name, request, response, event, source, path)


def parse_service(text: str, name: str, *, path: str | None = None) -> ServiceSpec:
    """Parse .srv text into the :class:`ServiceSpec` of ``name`` (``"pkg/srv/Name"``).

    Request and Response come from the two parts around the ``---`` line; the implicit
    ``Name_Event`` is synthesized. Raises :class:`~aiorobo.InterfaceError` on bad input.
    """
    split_canonical(name, ("srv",), path=path)
    lines, (sep,) = _split(text, name, 2, path)
    request = _part(lines, 0, sep, f"{name}_Request", path)
    response = _part(lines, sep + 1, len(lines), f"{name}_Response", path)
    return _service_from_parts(name, request, response, text, path, sep + 1)


def _derived_service(
    name: str,
    request: list[tuple[str, FieldType]],
    response: list[tuple[str, FieldType]],
    path: str | None,
    line: int,
) -> ServiceSpec:
    req = _synthesize(f"{name}_Request", request, path, line)
    resp = _synthesize(f"{name}_Response", response, path, line)
    return _service_from_parts(name, req, resp, req.source + "---\n" + resp.source, path, line)


def parse_action(text: str, name: str, *, path: str | None = None) -> ActionSpec:
    """Parse .action text into the :class:`ActionSpec` of ``name`` (``"pkg/action/Name"``).

    Goal, Result and Feedback come from the three parts; SendGoal, GetResult (each with its
    Event) and FeedbackMessage are synthesized as rcl_action defines them.
    """
    split_canonical(name, ("action",), path=path)
    lines, (first, second) = _split(text, name, 3, path)
    goal = _part(lines, 0, first, f"{name}_Goal", path)
    result = _part(lines, first + 1, second, f"{name}_Result", path)
    feedback = _part(lines, second + 1, len(lines), f"{name}_Feedback", path)
    uuid = ("goal_id", FieldType(_UUID))
    line = 1  # the synthesized types' fields point at the top of the .action file
    send_goal = _derived_service(
        f"{name}_SendGoal",
        [uuid, ("goal", FieldType(goal.name))],
        [("accepted", FieldType("bool")), ("stamp", FieldType(_TIME))],
        path,
        line,
    )
    get_result = _derived_service(
        f"{name}_GetResult",
        [uuid],
        [("status", FieldType("int8")), ("result", FieldType(result.name))],
        path,
        line,
    )
    feedback_message = _synthesize(
        f"{name}_FeedbackMessage", [uuid, ("feedback", FieldType(feedback.name))], path, line
    )
    return ActionSpec(
        name, goal, result, feedback, send_goal, get_result, feedback_message, text, path
    )
