"""The runtime's own messages live in ``aiorobo._msgs``; ``interfaces`` re-exports them; the
generated code reaches aiorobo only through ``aiorobo.codegen.runtime``."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from aiorobo.codegen import RUNTIME_PACKAGES, runtime_root, shipped_root

AIOROBO = Path(__file__).resolve().parents[2] / "aiorobo"


def _kind_modules(root: Path, prefix: str) -> list[str]:
    return [
        f"{prefix}.{init.parent.parent.name}.{init.parent.name}"
        for init in sorted(root.glob("*/*/__init__.py"))
    ]


def _imported_modules(path: Path) -> set[str]:
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return found


def test_every_runtime_type_is_the_same_class_in_interfaces() -> None:
    checked = 0
    for module_name in _kind_modules(runtime_root(), "aiorobo._msgs"):
        runtime = importlib.import_module(module_name)
        public = importlib.import_module(module_name.replace("aiorobo._msgs.", "interfaces.", 1))
        assert public.__all__ == runtime.__all__
        for name in runtime.__all__:
            assert getattr(public, name) is getattr(runtime, name), f"{module_name}.{name}"
            checked += 1
    assert checked >= 80
    from aiorobo._msgs.builtin_interfaces.msg import Time
    from interfaces.builtin_interfaces.msg import Time as PublicTime

    assert PublicTime is Time


def test_the_runtime_set_is_the_packages_in_msgs() -> None:
    packages = {p.name for p in runtime_root().iterdir() if (p / "__init__.py").exists()}
    assert packages == set(RUNTIME_PACKAGES)
    assert {"action_msgs", "builtin_interfaces", "rcl_interfaces"} <= packages
    for package in packages:  # the sources stay in the shipped tree, next to the others
        assert list((shipped_root() / package).glob("*/*.*msg")) or list(
            (shipped_root() / package).glob("*/*.srv")
        ), package


def test_generated_code_imports_only_the_runtime_module() -> None:
    allowed = {"aiorobo.codegen", "aiorobo.codegen.runtime"}
    files = sorted(runtime_root().glob("*/*/_*.py")) + sorted(shipped_root().glob("*/*/_*.py"))
    assert len(files) > 250
    for path in files:
        for module in _imported_modules(path):
            if module == "aiorobo" or module.startswith("aiorobo."):
                assert module in allowed or module.startswith("aiorobo._msgs."), (path, module)
    # re-exports are all an interfaces module of the runtime set holds
    shim = (shipped_root() / "builtin_interfaces" / "msg" / "_time.py").read_text()
    assert "class " not in shim and "aiorobo._msgs.builtin_interfaces.msg._time" in shim


def test_the_runtime_imports_its_own_messages_from_msgs() -> None:
    # the runtime's own packages come from aiorobo._msgs (the layers keep everything below
    # the generated packages from importing interfaces at all); tools/, testing/ and cli/ sit
    # above them and may use the public interfaces package
    above = ("tools", "testing", "cli", "_msgs")
    offenders = []
    for path in sorted(AIOROBO.rglob("*.py")):
        relative = path.relative_to(AIOROBO)
        if relative.parts[0] in above:
            continue
        for module in _imported_modules(path):
            parts = module.split(".")
            if parts[0] == "interfaces" and len(parts) > 1 and parts[1] in RUNTIME_PACKAGES:
                offenders.append(f"{relative}: {module}")
    assert offenders == []


def test_time_and_duration_helpers_come_from_the_runtime_module() -> None:
    from aiorobo import convert
    from aiorobo.codegen import runtime
    from interfaces.builtin_interfaces.msg import Duration, Time

    assert convert.TimeMixin is runtime.TimeMixin and issubclass(Time, runtime.TimeMixin)
    assert convert.DurationMixin is runtime.DurationMixin
    assert issubclass(Duration, runtime.DurationMixin)
    difference = Time(sec=3) - Time(sec=1, nanosec=5)
    assert type(difference) is Duration and difference.nanoseconds == 1_999_999_995
    assert Time(sec=1) + Duration(sec=2) == Time(sec=3)


def test_time_minus_time_finds_its_duration_in_a_fresh_process() -> None:
    # only Time is imported: its package's Duration is found without convert knowing it
    code = (
        "import sys\n"
        "from interfaces.builtin_interfaces.msg._time import Time\n"
        "assert 'aiorobo._msgs.builtin_interfaces.msg._duration' not in sys.modules\n"
        "d = Time(sec=2) - Time(sec=1)\n"
        "print(type(d).__module__, d.nanoseconds)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["aiorobo._msgs.builtin_interfaces.msg._duration", "1000000000"]


def test_a_runtime_type_referring_outside_the_set_is_a_clear_error() -> None:
    from aiorobo import InterfaceError, idl
    from aiorobo.codegen import runtime_files

    specs = dict(idl.load_tree(shipped_root()))
    specs["builtin_interfaces/msg/Stamped"] = idl.parse_message(
        "std_msgs/Header header\n", "builtin_interfaces/msg/Stamped"
    )
    with pytest.raises(InterfaceError, match=r"std_msgs/msg/Header .*RUNTIME_PACKAGES"):
        runtime_files(specs)
