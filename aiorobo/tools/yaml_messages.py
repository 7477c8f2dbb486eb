"""YAML/JSON text <-> messages, for the command line and scripts.

``message_from_text(Type, "{data: hi}")`` builds and validates a message from YAML (JSON is
YAML too) and raises :class:`MessageInputError` naming the field and the reason when the text
does not fit the type. ``message_to_data(msg)`` turns a message into plain Python data
(numpy arrays shortened unless ``full=True``), and ``message_to_yaml`` / ``message_to_json``
print it the way ``ros2 topic echo`` does.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pydantic
import yaml

from aiorobo import Message, MessageInputError

__all__ = [
    "ARRAY_LIMIT",
    "MessageInputError",
    "field_value",
    "message_from_data",
    "message_from_text",
    "message_maker",
    "message_to_data",
    "message_to_json",
    "message_to_yaml",
    "parse_text",
    "to_yaml",
]

#: arrays longer than this are shortened when printed (unless ``full``)
ARRAY_LIMIT = 16
_EDGE = 3


def parse_text(text: str, type_name: str = "message") -> Any:
    """The data of a YAML (or JSON) text; MessageInputError if it is not valid YAML."""
    try:
        return yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        raise MessageInputError(type_name, "", f"invalid YAML{where}: {problem}") from None


def _location(loc: tuple[int | str, ...]) -> str:
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        elif not str(part).startswith(("function-", "json-or-python", "lax-or-strict")):
            text += f".{part}" if text else str(part)
    return text


def message_from_data(msg_type: type[Any], data: Any) -> Any:
    """Build a ``msg_type`` message from plain data (a mapping, or None for the defaults)."""
    name = getattr(msg_type, "__ros_type__", msg_type.__name__)
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise MessageInputError(
            name, "", f"expected a mapping of field names to values, got {type(data).__name__}"
        )
    try:
        return msg_type.model_validate(dict(data))
    except pydantic.ValidationError as error:
        first = error.errors()[0]
        field = _location(tuple(first["loc"]))
        if first["type"] == "extra_forbidden":
            known = ", ".join(msg_type.model_fields) or "none"
            reason = f"no such field (the fields are: {known})"
            if "." in field:
                reason = "no such field"
        else:
            reason = str(first["msg"]).removeprefix("Value error, ")
        raise MessageInputError(name, field, reason) from None


def message_from_text(msg_type: type[Any], text: str) -> Any:
    """Build a ``msg_type`` message from YAML/JSON text (``"{data: hello}"``, ``"{}"``)."""
    name = getattr(msg_type, "__ros_type__", msg_type.__name__)
    return message_from_data(msg_type, parse_text(text, name))


#: ros2 topic pub's stamp keywords: a Time field given as ``now``, a Header given as ``auto``
_TIME_TYPE = "builtin_interfaces/msg/Time"
_HEADER_TYPE = "std_msgs/msg/Header"


def _field_class(msg_type: type[Any], field: str) -> type[Any] | None:
    info = getattr(msg_type, "model_fields", {}).get(field)
    annotation = getattr(info, "annotation", None)
    return annotation if isinstance(annotation, type) and issubclass(annotation, Message) else None


def _has_stamp_keyword(msg_type: type[Any], data: Any) -> bool:
    if not isinstance(data, Mapping):
        return False
    for field, value in data.items():
        inner = _field_class(msg_type, str(field))
        if inner is None:
            continue
        ros_type = getattr(inner, "__ros_type__", "")
        if (ros_type, value) in ((_TIME_TYPE, "now"), (_HEADER_TYPE, "auto")):
            return True
        if _has_stamp_keyword(inner, value):
            return True
    return False


def _with_stamps(msg_type: type[Any], data: Any, now_ns: int) -> Any:
    """``data`` with ``now`` (Time fields) and ``auto`` (Header fields) replaced."""
    if not isinstance(data, Mapping):
        return data
    stamp = {"sec": now_ns // 1_000_000_000, "nanosec": now_ns % 1_000_000_000}
    resolved: dict[Any, Any] = {}
    for field, value in data.items():
        inner = _field_class(msg_type, str(field))
        ros_type = getattr(inner, "__ros_type__", "") if inner is not None else ""
        if ros_type == _TIME_TYPE and value == "now":
            resolved[field] = stamp
        elif ros_type == _HEADER_TYPE and value == "auto":
            resolved[field] = {"stamp": stamp, "frame_id": ""}
        else:
            resolved[field] = _with_stamps(inner, value, now_ns) if inner is not None else value
    return resolved


def message_maker(msg_type: type[Any], text: str) -> tuple[Any, bool]:
    """A function ``make(now_ns)`` building a ``msg_type`` message from YAML text, with
    ros2 topic pub's keywords: ``now`` for a Time field, ``auto`` for a Header (the current
    stamp, an empty frame id), and whether the text uses them (then each message is built
    anew). The text is checked at once: MessageInputError names the field."""
    name = getattr(msg_type, "__ros_type__", msg_type.__name__)
    data = parse_text(text, name)
    stamped = _has_stamp_keyword(msg_type, data)

    def make(now_ns: int) -> Any:
        return message_from_data(
            msg_type, _with_stamps(msg_type, data, now_ns) if stamped else data
        )

    make(0)
    return make, stamped


def _array_summary(array: np.ndarray[Any, Any]) -> str:
    head = ", ".join(_scalar_text(v) for v in array[:_EDGE].tolist())
    tail = ", ".join(_scalar_text(v) for v in array[-_EDGE:].tolist())
    return f"<{array.dtype}[{array.size}]: {head}, ..., {tail}>"


def _scalar_text(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def _value(value: Any, full: bool) -> Any:
    if isinstance(value, Message):
        return message_to_data(value, full=full)
    if isinstance(value, np.ndarray):
        if not full and value.size > ARRAY_LIMIT:
            return _array_summary(value.reshape(-1))
        return value.tolist()
    if isinstance(value, (list, tuple)):
        if not full and len(value) > ARRAY_LIMIT:
            items = [_value(v, full) for v in value[:_EDGE]]
            return [*items, f"... {len(value) - _EDGE} more"]
        return [_value(v, full) for v in value]
    if isinstance(value, bytes):
        return list(value)
    return value


def message_to_data(msg: Any, *, full: bool = False) -> dict[str, Any]:
    """A message as nested dicts and lists (arrays longer than ARRAY_LIMIT shortened unless
    ``full``)."""
    return {name: _value(value, full) for name, value in msg.__dict__.items()}


class _Dumper(yaml.SafeDumper):
    """Block-style YAML as ros2 prints it (nested mappings indented, lists of scalars as
    ``- item`` lines)."""


def _float(dumper: yaml.SafeDumper, value: float) -> yaml.Node:
    if math.isnan(value):
        text = ".nan"
    elif math.isinf(value):
        text = ".inf" if value > 0 else "-.inf"
    else:
        text = repr(value)
    return dumper.represent_scalar("tag:yaml.org,2002:float", text)


_Dumper.add_representer(float, _float)


def to_yaml(data: Any) -> str:
    """Plain data as block YAML (keys in message order), ending with a newline."""
    text: str = yaml.dump(
        data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, allow_unicode=True
    )
    return text.removesuffix("...\n")


def message_to_yaml(msg: Any, *, full: bool = False) -> str:
    """A message as ``ros2 topic echo`` prints it (without the ``---`` separator)."""
    return to_yaml(message_to_data(msg, full=full))


def message_to_json(msg: Any, *, full: bool = True) -> str:
    """A message as one line of JSON (arrays in full unless ``full=False``)."""
    return json.dumps(message_to_data(msg, full=full), allow_nan=True, default=str)


def field_value(msg: Any, path: str) -> Any:
    """The value at a dotted field path (``"header.stamp.sec"``, ``"data[2]"``).

    Raises MessageInputError naming the first part that does not exist.
    """
    name = getattr(type(msg), "__ros_type__", type(msg).__name__)
    value = msg
    walked = ""
    for part in path.split("."):
        key, _, rest = part.partition("[")
        if key:
            if not isinstance(value, Message) or key not in type(value).model_fields:
                known = ", ".join(type(value).model_fields) if isinstance(value, Message) else ""
                hint = f" (fields here: {known})" if known else ""
                raise MessageInputError(
                    name, (walked + "." + key).lstrip("."), f"no such field{hint}"
                )
            value = getattr(value, key)
            walked = (walked + "." + key).lstrip(".")
        while rest:
            index_text, _, rest = rest.partition("]")
            rest = rest.removeprefix("[")
            try:
                value = value[int(index_text)]
            except (ValueError, IndexError, TypeError):
                raise MessageInputError(name, f"{walked}[{index_text}]", "no such index") from None
            walked += f"[{index_text}]"
    return value
