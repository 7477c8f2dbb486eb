"""Every definition text gives a working interface or an InterfaceError, nothing else.

Mutated ROS 2 test interface files (and shipped files, and the edge probes) go the whole way
a user's text goes: parsed as a message definition (the other test files as its ``MSG:``
sections, so nested types resolve), built into classes, a default message serialized,
decoded and compared, and its ``message_definition`` rebuilt into an equal class. Any other
exception fails the test. Bounded in examples and in time, to stay fast.
"""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import aiorobo
from aiorobo import InterfaceError, idl
from aiorobo.codegen import build_classes
from tests.idl.idl_probes import PROBES

TEST_FILES = Path("/usr/share/test_interface_files/msg")
SHIPPED = Path(__file__).resolve().parents[2] / "interfaces"
PACKAGE = "fuzz_msgs"


def _samples() -> dict[str, str]:
    found: dict[str, str] = {}
    if TEST_FILES.is_dir():
        for path in sorted(TEST_FILES.glob("*.msg")):
            # the test files refer to each other by bare name: give them one package
            found[path.stem] = path.read_text(encoding="utf-8")
    for name in ("std_msgs/msg/ColorRGBA", "geometry_msgs/msg/Point", "std_msgs/msg/String"):
        package, _, short = name.split("/")
        found.setdefault(short, (SHIPPED / package / "msg" / f"{short}.msg").read_text())
    return found


SAMPLES = _samples()
PIECES = [
    "int32",
    "uint64[]",
    "float32",
    "bool[<=3]",
    "string",
    "string<=3",
    "wstring",
    "byte[2]",
    "char",
    "BasicTypes",
    "Nested[]",
    "Missing",
    "std_msgs/Header",
    "String",
    "Point[2]",
    "[]",
    "[1, 2,]",
    '["a\\tb",]',
    '"\\x41"',
    '"\\n"',
    "'\\101'",
    "class",
    "self",
    "model_config",
    "=",
    "#",
    ",",
    " ",
    "\n",
    "---",
    "nan",
    "-1",
    "300",
    "é",
    "\\",
]

CASES = {"count": 0, "working": 0, "refused": 0}


def _definition(main: str) -> str:
    sections = [main]
    for short, text in SAMPLES.items():
        sections.append(f"\n{'=' * 80}\nMSG: {PACKAGE}/{short}\n{text}")
    return "".join(sections)


@st.composite
def mutated(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from([*SAMPLES.values(), *PROBES]))
    for _ in range(draw(st.integers(1, 4))):
        position = draw(st.integers(0, len(text)))
        piece = draw(st.sampled_from(PIECES))
        action = draw(st.sampled_from(["insert", "delete", "replace"]))
        if action == "insert":
            text = text[:position] + piece + text[position:]
        elif action == "delete":
            text = text[:position] + text[position + draw(st.integers(1, 6)) :]
        else:
            text = text[:position] + piece + text[position + len(piece) :]
    return text


def _closure(name: str, specs: dict[str, idl.MessageSpec]) -> dict[str, idl.MessageSpec]:
    """``name`` and the types it needs (so that only those classes get built)."""
    needed: dict[str, idl.MessageSpec] = {}
    pending = [name]
    while pending:
        current = pending.pop()
        if current in needed or current not in specs:
            continue
        needed[current] = specs[current]
        pending.extend(specs[current].nested_names())
    return needed


def _build(name: str, text: str) -> type:
    specs = _closure(name, idl.parse_definition(name, text))
    return build_classes(specs, resolve=aiorobo.get_interface)[name]


def _specs_of(cls: type) -> dict[str, idl.MessageSpec]:
    """The specs of a class and of every class nested in it (built classes are not registered)."""
    found: dict[str, idl.MessageSpec] = {}
    pending = [cls]
    while pending:
        current = pending.pop()
        spec = current.__ros_spec__  # type: ignore[attr-defined]
        if spec.name not in found:
            found[spec.name] = spec
            pending.extend(current._nested_classes().values())  # type: ignore[attr-defined]
    return found


def _works_or_refuses(main: str) -> None:
    name = f"{PACKAGE}/msg/Fuzzed"
    CASES["count"] += 1
    try:
        cls = _build(name, _definition(main))
        msg = cls()
    except InterfaceError as exc:
        assert str(exc)
        CASES["refused"] += 1
        return
    data = aiorobo.serialize(msg)
    assert aiorobo.serialize(aiorobo.deserialize(data, cls)) == data
    again = _build(name, idl.concatenate_definition(name, _specs_of(cls)))
    assert aiorobo.type_hash(again) == aiorobo.type_hash(cls)
    assert aiorobo.serialize(aiorobo.deserialize(data, again)) == data
    CASES["working"] += 1


@settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=list(HealthCheck),
    database=None,
)
@given(mutated())
def test_mutated_test_files_work_or_raise_interface_error(text: str) -> None:
    _works_or_refuses(text)


def test_every_probe_works_or_raises_interface_error() -> None:
    for text in PROBES:
        _works_or_refuses(text)
    assert CASES["working"] and CASES["refused"]
