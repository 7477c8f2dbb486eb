"""aiorobo's parser against ROS 2's own (rosidl_adapter + rosidl_parser), field by field.

The reference is Debian's ``python3-rosidl`` (with ``python3-empy``), installed for the system
Python by ``.ci/run``; the test interface files are Debian's ``ros2-test-interface-files``.
The reference runs in a subprocess of ``/usr/bin/python3``: it is not importable from our
virtual environment. Every file is compared: field names, types, bounds, defaults (as decoded
values) and constants; and every text ROS 2 refuses must be refused with InterfaceError.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

from aiorobo import InterfaceError, idl
from tests.idl.idl_probes import PROBES

SYSTEM_PYTHON = "/usr/bin/python3"
TEST_FILES = Path("/usr/share/test_interface_files")
SHIPPED = Path(__file__).resolve().parents[2] / "interfaces"
REFERENCE = Path(__file__).with_name("rosidl_reference.py")
_EXT = {"msg": ".msg", "srv": ".srv", "action": ".action"}
_IDL_BASE = {"bool": "boolean", "byte": "octet", "char": "uint8", "float32": "float"}
_IDL_BASE["float64"] = "double"

Case = dict[str, str]


def _reference_available() -> str | None:
    if not os.access(SYSTEM_PYTHON, os.X_OK):
        return f"{SYSTEM_PYTHON} not found"
    probe = subprocess.run(
        [SYSTEM_PYTHON, "-c", "import em, rosidl_adapter.msg, rosidl_parser.parser"],
        capture_output=True,
        timeout=60,
        check=False,
    )
    if probe.returncode != 0:
        return "python3-rosidl and python3-empy are not installed (Debian packages; .ci/run)"
    return None


def _file_cases(root: Path) -> list[Case]:
    cases = []
    for path in sorted(root.glob("**/*")):
        kind = path.parent.name
        if path.suffix != _EXT.get(kind):
            continue
        text = path.read_text(encoding="utf-8")
        package = path.parent.parent.name
        cases.append({"package": package, "kind": kind, "name": path.stem, "text": text})
    return cases


def _run_reference(cases: list[Case], tmp: Path) -> list[dict[str, Any]]:
    source, target = tmp / "cases.json", tmp / "results.json"
    source.write_text(json.dumps(cases), encoding="utf-8")
    subprocess.run(
        [SYSTEM_PYTHON, str(REFERENCE), str(source), str(target)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        timeout=300,
        check=True,
    )
    results: list[dict[str, Any]] = json.loads(target.read_text(encoding="utf-8"))
    assert len(results) == len(cases)
    return results


def _value(value: object) -> object:
    if isinstance(value, bytes):  # aiorobo's byte values; rosidl keeps the int
        return value[0]
    if isinstance(value, float) and not math.isfinite(value):
        # rosidl_parser reads a scalar inf/nan as an identifier (a str, the sign lost)
        return "nan" if math.isnan(value) else "inf"
    if isinstance(value, tuple):
        return tuple(_value(v) for v in value)
    return value


def _type_record(t: idl.FieldType) -> dict[str, Any]:
    return {
        "base": _IDL_BASE.get(t.base, t.base),
        "string_bound": t.string_bound,
        "array": t.array.value,
        "size": t.array_size,
    }


def _message_record(spec: idl.MessageSpec) -> dict[str, Any]:
    fields = [
        {
            "name": f.name,
            "type": _type_record(f.type),
            "default": None if f.default is None else repr(_value(f.default)),
        }
        for f in spec.wire_fields
    ]
    constants = [
        {"name": c.name, "type": _IDL_BASE.get(c.type, c.type), "value": repr(_value(c.value))}
        for c in spec.constants
    ]
    return {"fields": fields, "constants": constants}


def _aiorobo(case: Case) -> dict[str, Any]:
    name = f"{case['package']}/{case['kind']}/{case['name']}"
    parse = {"msg": idl.parse_message, "srv": idl.parse_service, "action": idl.parse_action}
    spec = parse[case["kind"]](case["text"], name)  # type: ignore[operator]
    messages = [spec] if isinstance(spec, idl.MessageSpec) else spec.messages()  # type: ignore[attr-defined]
    return {m.name: _message_record(m) for m in messages}


def _reference_record(record: dict[str, Any]) -> dict[str, Any]:
    # rosidl_parser gives a string constant the bound of its own value; only the base matters.
    constants = [
        {"name": c["name"], "type": c["type"]["base"], "value": c["value"]}
        for c in record["constants"]
    ]
    return {"fields": record["fields"], "constants": constants}


def _compare(cases: list[Case], results: list[dict[str, Any]]) -> list[str]:
    mismatches = []
    for case, result in zip(cases, results, strict=True):
        label = f"{case['package']}/{case['kind']}/{case['name']}: {case['text']!r}"
        try:
            mine = _aiorobo(case)
        except InterfaceError as exc:
            if result["ok"]:
                mismatches.append(f"{label}: aiorobo refuses ({exc}); ROS 2 accepts")
            continue
        if not result["ok"]:
            mismatches.append(f"{label}: aiorobo accepts; ROS 2 refuses ({result['error']})")
            continue
        for name, record in result["messages"].items():
            if name not in mine:
                mismatches.append(f"{label}: aiorobo lacks {name}")
            elif mine[name] != _reference_record(record):
                theirs = _reference_record(record)
                mismatches.append(
                    f"{label}: {name} differs:\n  aiorobo {mine[name]}\n  ROS 2   {theirs}"
                )
    return mismatches


@pytest.fixture(scope="module")
def reference_ready() -> None:
    reason = _reference_available()
    if reason is not None:
        pytest.skip(reason)


def test_test_interface_files_parse_as_ros2_parses_them(
    reference_ready: None, tmp_path: Path
) -> None:
    if not TEST_FILES.is_dir():
        pytest.skip("ros2-test-interface-files is not installed (Debian package; .ci/run)")
    cases = _file_cases(TEST_FILES)
    assert len(cases) >= 15
    assert _compare(cases, _run_reference(cases, tmp_path)) == []


def test_shipped_interfaces_parse_as_ros2_parses_them(
    reference_ready: None, tmp_path: Path
) -> None:
    cases = _file_cases(SHIPPED)
    assert len(cases) > 200
    assert _compare(cases, _run_reference(cases, tmp_path)) == []


def test_edge_probes_accepted_and_refused_as_ros2_does(
    reference_ready: None, tmp_path: Path
) -> None:
    cases = [{"package": "probe", "kind": "msg", "name": "Probe", "text": t} for t in PROBES]
    results = _run_reference(cases, tmp_path)
    assert any(r["ok"] for r in results) and not all(r["ok"] for r in results)
    assert _compare(cases, results) == []
