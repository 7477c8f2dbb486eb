"""ROS 2's own parse of interface files, run with the system Python that has python3-rosidl.

Usage: ``/usr/bin/python3 rosidl_reference.py CASES.json RESULTS.json``. Each case is
``{"package", "kind", "name", "text"}``. The file goes through ROS 2's real pipeline:
rosidl_adapter turns the .msg/.srv/.action text into .idl, rosidl_parser parses that .idl,
and array defaults are evaluated as the C++ generator evaluates them. Each result is
``{"ok": true, "messages": {canonical name: {"fields": [...], "constants": [...]}}}`` or
``{"ok": false, "error": "..."}``. Values are given as their Python ``repr``.

This script only imports rosidl when run; it is not imported by the test suite.
"""

from __future__ import annotations

import ast
import contextlib
import io
import json
import pathlib
import sys
import tempfile
import warnings
from typing import Any

_EXTENSIONS = {"msg": ".msg", "srv": ".srv", "action": ".action"}


def _type_record(definition: Any, type_: Any) -> dict[str, Any]:
    array, size = "scalar", None
    if isinstance(type_, definition.Array):
        array, size, type_ = "fixed", type_.size, type_.value_type
    elif isinstance(type_, definition.BoundedSequence):
        array, size, type_ = "bounded", type_.maximum_size, type_.value_type
    elif isinstance(type_, definition.UnboundedSequence):
        array, type_ = "unbounded", type_.value_type
    bound = None
    if isinstance(type_, definition.BasicType):
        base = type_.typename
    elif isinstance(type_, definition.BoundedString):
        base, bound = "string", type_.maximum_size
    elif isinstance(type_, definition.UnboundedString):
        base = "string"
    elif isinstance(type_, definition.BoundedWString):
        base, bound = "wstring", type_.maximum_size
    elif isinstance(type_, definition.UnboundedWString):
        base = "wstring"
    else:
        base = "/".join([*type_.namespaces, type_.name])
    return {"base": base, "string_bound": bound, "array": array, "size": size}


def _default(member: Any, record: dict[str, Any]) -> str | None:
    if not member.has_annotation("default"):
        return None
    value = member.get_annotation_value("default")["value"]
    if record["array"] != "scalar":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            value = tuple(ast.literal_eval(value))
    return repr(value)


def _message_record(definition: Any, message: Any) -> tuple[str, dict[str, Any]]:
    namespaced = message.structure.namespaced_type
    name = "/".join([*namespaced.namespaces, namespaced.name])
    fields = []
    for member in message.structure.members:
        record = _type_record(definition, member.type)
        fields.append({"name": member.name, "type": record, "default": _default(member, record)})
    constants = [
        {"name": c.name, "type": _type_record(definition, c.type), "value": repr(c.value)}
        for c in message.constants
    ]
    return name, {"fields": fields, "constants": constants}


def _messages(definition: Any, element: Any) -> list[Any]:
    if isinstance(element, definition.Message):
        return [element]
    if isinstance(element, definition.Service):
        return [element.request_message, element.response_message]
    return [
        element.goal,
        element.result,
        element.feedback,
        *_messages(definition, element.send_goal_service),
        *_messages(definition, element.get_result_service),
        element.feedback_message,
    ]


def _run_case(case: dict[str, str], root: pathlib.Path) -> dict[str, Any]:
    from rosidl_adapter.action import convert_action_to_idl
    from rosidl_adapter.msg import convert_msg_to_idl
    from rosidl_adapter.srv import convert_srv_to_idl
    from rosidl_parser import definition
    from rosidl_parser.parser import parse_idl_file

    converters = {"msg": convert_msg_to_idl, "srv": convert_srv_to_idl}
    converters["action"] = convert_action_to_idl
    package, kind, name = case["package"], case["kind"], case["name"]
    package_dir = root / package
    source = pathlib.Path(kind, name + _EXTENSIONS[kind])
    (package_dir / kind).mkdir(parents=True, exist_ok=True)
    (package_dir / source).write_text(case["text"], encoding="utf-8")
    out_dir = root / "out" / package / kind
    try:
        with contextlib.redirect_stderr(io.StringIO()):
            idl_file = converters[kind](package_dir, package, source, out_dir)
            locator = definition.IdlLocator(out_dir, idl_file.name)
            content = parse_idl_file(locator).content
        # Array defaults are evaluated as the C++ generator evaluates them (literal_eval).
        messages: dict[str, Any] = {}
        for kind_type in (definition.Message, definition.Service, definition.Action):
            for element in content.get_elements_of_type(kind_type):
                for message in _messages(definition, element):
                    key, record = _message_record(definition, message)
                    messages[key] = record
    except BaseException as exc:
        if isinstance(exc, KeyboardInterrupt):
            raise
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
    return {"ok": True, "messages": messages}


def main() -> None:
    """Read the cases from the JSON file argv[1]; write the results to the file argv[2].

    (The converters print progress on stdout, so the results go to a file.)
    """
    cases = json.loads(pathlib.Path(sys.argv[1]).read_text(encoding="utf-8"))
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for index, case in enumerate(cases):
            results.append(_run_case(case, pathlib.Path(tmp, str(index))))
    pathlib.Path(sys.argv[2]).write_text(json.dumps(results), encoding="utf-8")


if __name__ == "__main__":
    main()
