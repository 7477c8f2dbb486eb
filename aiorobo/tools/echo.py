"""How ``aiorobo topic echo`` prints messages: YAML documents (``---`` after each, as
``ros2 topic echo``), one JSON object a line, or CSV rows; optionally one field only."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from typing import Any, Literal

from aiorobo import Message
from aiorobo.tools.yaml_messages import field_value, message_to_data, to_yaml

__all__ = ["EchoFormat", "EchoFormatter", "flatten"]

EchoFormat = Literal["yaml", "json", "csv"]


def flatten(data: Any) -> list[Any]:
    """Every scalar of nested dicts and lists, depth first (a CSV row)."""
    if isinstance(data, dict):
        return [v for value in data.values() for v in flatten(value)]
    if isinstance(data, list):
        return [v for item in data for v in flatten(item)]
    return [data]


def _plain(value: Any, full: bool) -> Any:
    if isinstance(value, Message):
        return message_to_data(value, full=full)
    data = message_to_data(_Wrap(value), full=full)["value"]
    return data


class _Wrap:
    """Lets a bare field value go through the same conversion as message fields."""

    def __init__(self, value: Any) -> None:
        self.__dict__["value"] = value


@dataclass(frozen=True, slots=True)
class EchoFormatter:
    """Turns each message into the text to print (with its trailing newline)."""

    fmt: EchoFormat = "yaml"
    field: str | None = None
    full: bool = False

    def data(self, msg: Any) -> Any:
        """The plain data printed for ``msg`` (the selected field, or the whole message);
        CSV and JSON always carry arrays in full."""
        full = self.full or self.fmt != "yaml"
        value = field_value(msg, self.field) if self.field else msg
        return _plain(value, full)

    def format(self, msg: Any) -> str:
        """The text for one message."""
        data = self.data(msg)
        if self.fmt == "json":
            return json.dumps(data, allow_nan=True, default=str) + "\n"
        if self.fmt == "csv":
            out = io.StringIO()
            csv.writer(out, lineterminator="\n").writerow(
                str(v).lower() if isinstance(v, bool) else v for v in flatten(data)
            )
            return out.getvalue()
        if isinstance(data, (dict, list)):
            return to_yaml(data) + "---\n"
        return to_yaml(data).removesuffix("\n...\n").rstrip("\n") + "\n---\n"
