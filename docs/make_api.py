"""Write docs/api.md from the docstrings of aiorobo's public names.

python docs/make_api.py          # rewrite docs/api.md
python docs/make_api.py --check  # exit 1 if docs/api.md is out of date
"""

from __future__ import annotations

import enum
import importlib
import inspect
import sys
from pathlib import Path
from typing import Any

OUT = Path(__file__).resolve().parent / "api.md"

#: (module, title); a module's names are its ``__all__`` (or, lacking one, its public names)
SECTIONS = [
    ("aiorobo", "aiorobo"),
    ("aiorobo.params", "aiorobo.params (`node.parameters`)"),
    ("aiorobo.bag", "aiorobo.bag (record, read, play, info)"),
    ("aiorobo.filters", "aiorobo.filters (message_filters)"),
    ("aiorobo.convert", "aiorobo.convert (numpy and time conversions)"),
    ("aiorobo.lifecycle", "aiorobo.lifecycle (managed nodes)"),
    ("aiorobo.testing", "aiorobo.testing"),
    ("aiorobo.pytest_plugin", "aiorobo.pytest_plugin (fixtures)"),
    ("aiorobo.blocking", "aiorobo.blocking (synchronous facade)"),
    ("aiorobo.tf", "aiorobo.tf (tf2: transform buffer, listener, broadcasters)"),
]

#: what ``node.logger`` is, for the reference (a stdlib logger has no aiorobo docstring)
LOGGER_NOTE = """### `node.logger`

A standard `logging.Logger` named after the node (`/robot1/talker` -> `robot1.talker`), at
ROS's default severity INFO. Its records print on the console in rclpy's format
(`[INFO] [1700000000.123456] [talker]: text`) unless the application configured logging
itself, and are published on `/rosout` while the node runs. The logger-level services
(`<node>/get_logger_levels`, `<node>/set_logger_levels`) read and set its level.
"""

INTERFACES_NOTE = """## The `interfaces` package

Every interface of ROS 2 Jazzy's core set, generated from the `.msg`, `.srv` and `.action`
files under `interfaces/` (`python -m aiorobo.codegen` regenerates them, `--check` verifies):
`from interfaces.<package>.msg import <Type>`, `.srv`, `.action`. Modules import lazily.

- A message is an `aiorobo.Message` (pydantic): fields validate on construction and on
  assignment; `msg.model_copy()` gives a mutable copy of a sealed (published) one.
- A service type (`AddTwoInts`) is a namespace of `Request`, `Response` and `Event`; an
  action type (`Fibonacci`) of `Goal`, `Result`, `Feedback`, `SendGoal`, `GetResult` and
  `FeedbackMessage`.
- Numeric arrays are numpy arrays (`msg.data.tolist()` for a list,
  `np.array_equal(a.data, b.data)` to compare); lists are accepted on input.
- Type names and hashes: `aiorobo.type_name(String)`, `aiorobo.type_hash(String)`; a name to
  its class: `aiorobo.get_interface("std_msgs/msg/String")`.

Packages: {packages}.
"""


def _public_names(module: Any) -> list[str]:
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n in dir(module) if not n.startswith("_")]
    return sorted(n for n in names if _documented(getattr(module, n, None)))


def _documented(obj: Any) -> bool:
    """Leave out what is not aiorobo's API: typing helpers, modules, plain constants."""
    if obj is None or inspect.ismodule(obj) or isinstance(obj, bool):
        return False
    return getattr(obj, "__module__", "") != "typing"


def _doc(obj: Any) -> str:
    return inspect.cleandoc(obj.__doc__) if obj.__doc__ else ""


def _value(value: Any) -> str:
    if isinstance(value, str):
        return '""' if value == "" else repr(value)
    if isinstance(value, enum.Enum):
        return f"{type(value).__name__}.{value.name}"
    if inspect.isfunction(value):
        return value.__name__
    return repr(value)


def _signature(name: str, obj: Any) -> str:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return name
    parts: list[str] = []
    for parameter in signature.parameters.values():
        if parameter.name == "self":
            continue
        text = parameter.name
        if parameter.kind is parameter.VAR_POSITIONAL:
            text = f"*{text}"
        elif parameter.kind is parameter.VAR_KEYWORD:
            text = f"**{text}"
        elif parameter.kind is parameter.KEYWORD_ONLY and not any(p.startswith("*") for p in parts):
            parts.append("*")
        if parameter.annotation is not parameter.empty:
            text += f": {_annotation(parameter.annotation)}"
        if parameter.default is not parameter.empty:
            text += f" = {_value(parameter.default)}"
        parts.append(text)
    returned = ""
    if signature.return_annotation is not signature.empty:
        returned = f" -> {_annotation(signature.return_annotation)}"
    return f"{name}({', '.join(parts)}){returned}"


def _annotation(annotation: Any) -> str:
    text = annotation if isinstance(annotation, str) else inspect.formatannotation(annotation)
    return text.replace("typing.", "")


def _describe_class(name: str, cls: type) -> list[str]:
    if issubclass(cls, enum.Enum):
        members = ", ".join(f"`{m.name}`" for m in cls)
        return [f"### enum `{name}`", "", _doc(cls), "", f"Members: {members}.", ""]
    lines = [f"### class `{_signature(name, cls).removesuffix(' -> None')}`", "", _doc(cls), ""]
    members: dict[str, Any] = {}
    for klass in reversed(cls.__mro__):  # aiorobo's own classes only (not pydantic's)
        if klass.__module__.startswith("aiorobo"):
            members.update(vars(klass))
    for attr, member in sorted(members.items()):
        if attr.startswith("_") and attr not in ("__aiter__", "__aenter__"):
            continue
        target = member.fget if isinstance(member, property) else member
        if isinstance(target, (staticmethod, classmethod)):
            target = target.__func__
        if not callable(target) or not getattr(target, "__doc__", None):
            continue
        label = attr if isinstance(member, property) else _signature(attr, target)
        first = _doc(target).split("\n\n")[0].replace("\n", " ")
        lines.append(f"- `{label}`: {first}")
    return [*lines, ""]


def _describe(name: str, obj: Any) -> list[str]:
    if inspect.isclass(obj):
        return _describe_class(name, obj)
    if callable(obj):
        if type(obj).__name__ == "FixtureFunctionDefinition":
            return [f"### fixture `{name}`", "", _doc(obj), ""]
        return [f"### `{_signature(name, obj)}`", "", _doc(obj), ""]
    return [f"### `{name}`", "", f"`{obj!r}`", ""]


def render() -> str:
    out = [
        "# API reference",
        "",
        "Generated from the docstrings by `python docs/make_api.py`; do not edit by hand.",
        "",
    ]
    for module_name, title in SECTIONS:
        module = importlib.import_module(module_name)
        out += [f"## {title}", "", _doc(module), ""]
        if module_name == "aiorobo":
            out += [*LOGGER_NOTE.splitlines(), ""]
        for name in _public_names(module):
            out += _describe(name, getattr(module, name))
    root = Path(__file__).resolve().parents[1] / "interfaces"
    packages = sorted(p.name for p in root.iterdir() if (p / "__init__.py").exists())
    out += INTERFACES_NOTE.format(packages=", ".join(f"`{p}`" for p in packages)).splitlines()
    return "\n".join(line.rstrip() for line in out).rstrip() + "\n"


def main() -> int:
    text = render()
    if "--check" in sys.argv:
        current = OUT.read_text() if OUT.exists() else ""
        if current != text:
            print("docs/api.md is out of date: run python docs/make_api.py")
            return 1
        return 0
    OUT.write_text(text)
    print(f"wrote {OUT} ({len(text.splitlines())} lines)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
