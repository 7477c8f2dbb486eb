"""Structural figures of the aiorobo package, read from its source with :mod:`ast`.

``python tests/architecture/structure.py [REPO_ROOT]`` prints, for the hand-written modules of
``aiorobo/`` (generated ``aiorobo/_msgs`` left out):

- modules: how many, how many flat in the package root, their median and largest line counts;
- import cycles: strongly connected components of the module import graph, counting every
  import (module level, inside functions, and under ``if TYPE_CHECKING:``);
- private cross-module accesses: ``obj._name`` where ``obj`` is not ``self``/``cls``/
  ``super()`` nor a module from outside the package, and the accessing module does not
  define ``_name`` itself (as ``def _name``, a class or module attribute, or
  ``self._name = ...``), plus ``from aiorobo.x import _name`` of another module's private name;
- private-module imports from ``aiorobo.cli`` and ``aiorobo.tools``: imports of an
  ``aiorobo._x`` module (or one below it) outside their own package;
- the test-to-source line ratio: lines of ``tests/**/*.py`` over lines of the hand-written
  ``aiorobo/**/*.py``.

The test beside this file holds the runtime to zero cycles and zero private accesses.
"""

from __future__ import annotations

import ast
import statistics
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

GENERATED = ("aiorobo._msgs",)


@dataclass
class Module:
    """One parsed module of the package."""

    name: str
    path: Path
    tree: ast.Module
    lines: int
    is_package: bool
    imports: set[str] = field(default_factory=set)


def module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def load(root: Path, package: str = "aiorobo") -> dict[str, Module]:
    """Every hand-written module of ``package`` under ``root``, by dotted name."""
    modules: dict[str, Module] = {}
    for path in sorted((root / package).rglob("*.py")):
        name = module_name(root, path)
        if any(name == g or name.startswith(g + ".") for g in GENERATED):
            continue
        text = path.read_text(encoding="utf-8")
        modules[name] = Module(
            name, path, ast.parse(text), len(text.splitlines()), path.name == "__init__.py"
        )
    for module in modules.values():
        module.imports = set(_imports(module, modules))
    return modules


def _resolve(module: Module, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = module.name.split(".")
    if not module.is_package:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


def _imports(module: Module, modules: dict[str, Module]) -> Iterator[str]:
    """The package's modules that ``module`` imports (submodules named in ``from p import m``
    count as imports of ``p.m``, not of ``p``)."""
    for node in ast.walk(module.tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _known(alias.name, modules)
                if target:
                    yield target
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, node)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                target = sub if sub in modules else _known(base, modules)
                if target and target != module.name:
                    yield target


def _known(name: str, modules: dict[str, Module]) -> str | None:
    if any(name == g or name.startswith(g + ".") for g in GENERATED):
        return None  # generated code is not counted (nor its parent package as imported)
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def cycles(modules: dict[str, Module]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0

    def visit(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(modules[v].imports):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    sys.setrecursionlimit(10_000)
    for name in sorted(modules):
        if name not in index:
            visit(name)
    return found


def _defined_private_names(tree: ast.Module) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif (
            isinstance(node, ast.Attribute)
            and isinstance(node.ctx, ast.Store)
            and _is_self(node.value)
        ):
            names.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return {n for n in names if _private(n)}


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _is_self(node: ast.expr) -> bool:
    if isinstance(node, ast.Name) and node.id in ("self", "cls"):
        return True
    return (
        isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "super"
    )


def _outside_modules(tree: ast.Module) -> set[str]:
    """Names bound by ``import x`` of modules outside the package (``os._exit`` is theirs)."""
    return {
        (alias.asname or alias.name).split(".")[0]
        for node in ast.walk(tree)
        if isinstance(node, ast.Import)
        for alias in node.names
        if not alias.name.startswith("aiorobo")
    }


def private_accesses(modules: dict[str, Module]) -> list[str]:
    """``module:line name`` for each private access across modules."""
    found: list[str] = []
    for module in modules.values():
        own = _defined_private_names(module.tree)
        outside = _outside_modules(module.tree)
        for node in ast.walk(module.tree):
            if (
                isinstance(node, ast.Attribute)
                and _private(node.attr)
                and not _is_self(node.value)
                and not (isinstance(node.value, ast.Name) and node.value.id in outside)
                and node.attr not in own
            ):
                found.append(f"{module.name}:{node.lineno} .{node.attr}")
            elif isinstance(node, ast.ImportFrom) and node.module:
                source = _resolve(module, node)
                for alias in node.names:
                    if _private(alias.name) and f"{source}.{alias.name}" not in modules:
                        found.append(f"{module.name}:{node.lineno} import {alias.name}")
    return sorted(found)


def private_module_imports(modules: dict[str, Module], packages: Iterable[str]) -> list[str]:
    """Imports of another package's private modules from within ``packages``."""
    found: list[str] = []
    for module in modules.values():
        home = next((p for p in packages if module.name.startswith(p)), None)
        if home is None:
            continue
        for target in sorted(module.imports):
            if target.startswith(home):
                continue
            if any(_private(part) for part in target.split(".")):
                found.append(f"{module.name} -> {target}")
    return found


def count_lines(paths: Iterable[Path]) -> int:
    return sum(len(p.read_text(encoding="utf-8").splitlines()) for p in paths)


def report(root: Path) -> str:
    modules = load(root)
    sizes = [m.lines for m in modules.values()]
    flat = [n for n, m in modules.items() if n.count(".") == 1 and not m.is_package]
    found_cycles = cycles(modules)
    accesses = private_accesses(modules)
    tool_imports = private_module_imports(modules, ("aiorobo.cli", "aiorobo.tools"))
    source = count_lines(m.path for m in modules.values())
    tests = count_lines((root / "tests").rglob("*.py"))
    largest = max(modules.values(), key=lambda m: m.lines)
    lines = [
        f"modules: {len(modules)} (flat in aiorobo/: {len(flat)}), median "
        f"{statistics.median(sizes):.0f} lines, largest {largest.name} ({largest.lines})",
        f"import cycles: {len(found_cycles)} ({sum(len(c) for c in found_cycles)} modules in them)",
        *(f"  cycle: {' '.join(c)}" for c in found_cycles),
        f"private cross-module accesses: {len(accesses)}",
        f"private-module imports from cli/ and tools/: {len(tool_imports)}",
        f"test/source lines: {tests}/{source} = {tests / source:.2f}",
    ]
    if "-v" in sys.argv:
        lines += ["", *accesses, "", *tool_imports]
    return "\n".join(lines)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("-")]
    print(report(Path(args[0]) if args else Path(__file__).resolve().parents[2]))
