"""Write docs/api.md from the docstrings of aiorobo's public names.

python docs/make_api.py          # rewrite docs/api.md
python docs/make_api.py --check  # exit 1 if docs/api.md is out of date
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
from pathlib import Path
from typing import Any

OUT = Path(__file__).resolve().parent / "api.md"

#: (module, title); for ``aiorobo`` the names are its lazy re-exports, elsewhere ``__all__``
SECTIONS = [
    ("aiorobo", "aiorobo"),
    ("aiorobo.filters", "aiorobo.filters (message_filters)"),
    ("aiorobo.testing", "aiorobo.testing"),
    ("aiorobo.pytest_plugin", "aiorobo.pytest_plugin (fixtures)"),
    ("aiorobo.blocking", "aiorobo.blocking (synchronous facade)"),
]


def _public_names(module: Any) -> list[str]:
    if module.__name__ == "aiorobo":
        return sorted(n for n in dir(module) if not n.startswith("_") and n != "annotations")
    return sorted(getattr(module, "__all__", []))


def _doc(obj: Any) -> str:
    return inspect.cleandoc(obj.__doc__) if obj.__doc__ else ""


def _signature(name: str, obj: Any) -> str:
    try:
        text = str(inspect.signature(obj))
    except (TypeError, ValueError):
        return name
    text = text.replace("'", "").replace("(self, ", "(").replace("(self)", "()")
    text = re.sub(r"<function (\w+) at 0x[0-9a-f]+>", r"\1", text)  # stable across runs
    return f"{name}{text}"


def _describe_class(name: str, cls: type) -> list[str]:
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
        for name in _public_names(module):
            obj = getattr(module, name)
            if inspect.ismodule(obj):
                continue
            out += _describe(name, obj)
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
