"""The runtime's structure, checked from its source (see structure.py beside this file): no
import cycles, no reaching into another module's private names, and a CLI and tools that use
the public API only."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.architecture import structure

ROOT = Path(__file__).resolve().parents[2]
#: what the hot paths read of the channel (aiorobo._channel documents these inlined copies)
#: and of a message's seal; owned by the transport and message layers
HOT_PATH_NAMES = {"_items", "_limit", "_evicting", "_checkpoint_at", "_last_taken", "_seal"}
#: the runtime above the transport: endpoints, actions, node, context, tools and CLI
RUNTIME = (
    "aiorobo._endpoint",
    "aiorobo._publisher",
    "aiorobo._subscription",
    "aiorobo._service",
    "aiorobo._supervisor",
    "aiorobo._node",
    "aiorobo._timer",
    "aiorobo._context",
    "aiorobo._run",
    "aiorobo._rosout",
    "aiorobo._builtin_services",
    "aiorobo.actions",
    "aiorobo.params",
    "aiorobo.graph",
    "aiorobo.blocking",
    "aiorobo.cli",
    "aiorobo.tools",
)


@pytest.fixture(scope="module")
def modules() -> dict[str, structure.Module]:
    return structure.load(ROOT)


def _in(name: str, prefixes: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def test_no_import_cycle(modules: dict[str, structure.Module]) -> None:
    assert structure.cycles(modules) == []


def test_the_runtime_touches_no_private_name_of_another_module(
    modules: dict[str, structure.Module],
) -> None:
    found = [
        access
        for access in structure.private_accesses(modules)
        if _in(access.split(":")[0], RUNTIME)
        and access.rsplit(" ", 1)[-1].lstrip(".") not in HOT_PATH_NAMES
        and not access.endswith("import _SealedPrivate")
        and not access.endswith("._aiorobo_flags_bare")  # the CLI's own marker on typer's class
    ]
    assert found == []


def test_cli_and_tools_import_no_private_module(modules: dict[str, structure.Module]) -> None:
    assert structure.private_module_imports(modules, ("aiorobo.cli", "aiorobo.tools")) == []


def test_the_counter_sees_a_cycle_and_a_private_access(tmp_path: Path) -> None:
    package = tmp_path / "aiorobo"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("from aiorobo import b\n\ndef f(x):\n    return x._hidden\n")
    (package / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from aiorobo import a\n"
    )
    modules = structure.load(tmp_path)
    assert structure.cycles(modules) == [["aiorobo.a", "aiorobo.b"]]
    assert structure.private_accesses(modules) == ["aiorobo.a:4 ._hidden"]


def _layer_entries() -> list[str]:
    import tomllib

    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    (layers,) = [
        c["layers"]
        for c in config["tool"]["importlinter"]["contracts"]
        if c["type"] == "layers" and not c.get("containers")
    ]
    return [name.strip() for layer in layers for name in layer.split("|")]


def test_every_module_is_in_a_layer_of_the_import_contract(
    modules: dict[str, structure.Module],
) -> None:
    entries = _layer_entries()
    assert all("(" not in entry for entry in entries), "no optional layer entries"
    missing = [name for name in modules if name != "aiorobo" and not _in(name, tuple(entries))]
    assert missing == [], (
        "modules in no layer: add them to the layers of [tool.importlinter] in pyproject.toml "
        "(and to docs/architecture.md)"
    )
