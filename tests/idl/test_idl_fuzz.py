"""Random and mutated text: the parsers raise InterfaceError and nothing else, quickly."""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aiorobo import InterfaceError
from aiorobo.idl import parse_action, parse_definition, parse_message, parse_service

INTERFACES = Path(__file__).resolve().parents[2] / "interfaces"
SAMPLES = sorted(
    p.read_text() for p in INTERFACES.rglob("*") if p.suffix in (".msg", ".srv", ".action")
)
TOKENS = [
    "int8",
    "uint64",
    "float32",
    "float64",
    "bool",
    "byte",
    "char",
    "string",
    "wstring",
    "Header",
    "std_msgs/Header",
    "p/msg/X",
    "time",
    "[",
    "]",
    "[<=",
    "<=",
    "[3]",
    "[]",
    "=",
    " = ",
    "#",
    '"',
    "'",
    "\\",
    ",",
    "---",
    "\n",
    "\t",
    " ",
    "x",
    "X_Y",
    "0x1F",
    "-1",
    "1e39",
    "nan",
    "true",
    "255",
    "256",
    "9" * 30,
    "é",
    "\r\n",
    "\x00",
    "=" * 80,
    "MSG: p/X",
    "MSG:",
    "IDL: p/msg/X",
    "AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAa",
    "a__b",
    "_",
]

token_text = st.lists(st.sampled_from(TOKENS), max_size=40).map("".join)
any_text = st.one_of(st.text(max_size=200), token_text)


@st.composite
def mutated(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from(SAMPLES))
    for _ in range(draw(st.integers(1, 6))):
        position = draw(st.integers(0, len(text)))
        action = draw(st.sampled_from(["insert", "delete", "replace"]))
        piece = draw(st.sampled_from(TOKENS))
        if action == "insert":
            text = text[:position] + piece + text[position:]
        elif action == "delete":
            text = text[:position] + text[position + draw(st.integers(1, 8)) :]
        else:
            text = text[:position] + piece + text[position + len(piece) :]
    return text


def check(text: str) -> None:
    for parse, name in [
        (parse_message, "p/msg/T"),
        (parse_service, "p/srv/T"),
        (parse_action, "p/action/T"),
        (parse_definition, "p/msg/T"),
        (parse_definition, "p/srv/T_Event"),
    ]:
        try:
            parse(text, name)  # type: ignore[operator]
        except InterfaceError as exc:
            assert str(exc)


FUZZ = settings(max_examples=250, deadline=1000, suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(any_text)
def test_random_text(text: str) -> None:
    check(text)


@FUZZ
@given(mutated())
def test_mutated_real_files(text: str) -> None:
    check(text)


@FUZZ
@given(st.lists(token_text, min_size=1, max_size=4))
def test_definition_shaped_text(sections: list[str]) -> None:
    check(("\n" + "=" * 80 + "\nMSG: p/X\n").join(sections))


def test_backtracking_prone_names_are_fast() -> None:
    long_name = "A" * 5000 + "a"
    for text in [f"int32 {long_name}=1\n", f"int32 {'a_' * 5000}_\n", f"{long_name}_ x\n"]:
        try:
            parse_message(text, "p/msg/T")
        except InterfaceError:
            pass
        else:  # pragma: no cover - every one of these is invalid
            raise AssertionError(text)
