"""Specs -> Python message classes: generated files, or classes built at runtime.

- :func:`main` is ``python -m aiorobo.codegen [--check] [SRC_ROOT] [--out OUT]`` (and
  ``aiorobo interface generate``): it regenerates the shipped ``interfaces/`` tree, or writes a
  user's interface packages; ``--check`` only reports stale files (for CI);
- :func:`generate_files` returns the generated sources without writing them;
- :func:`build_classes` builds the same classes at runtime, without writing files;
- :func:`shipped_root` is the folder of the shipped ``interfaces`` package;
- :data:`RUNTIME_PACKAGES` are generated into :func:`runtime_root` (``aiorobo/_msgs``) by
  :func:`runtime_files`, and ``interfaces`` re-exports them (the same class objects);
- :mod:`aiorobo.codegen.runtime` is the one module that generated code imports.

Inside: ``_specs`` (spec-set helpers), ``_render`` (one module's source), ``_generate`` (files
and the command line), ``_build`` (runtime classes).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from aiorobo.codegen._build import build_classes
    from aiorobo.codegen._generate import (
        RUNTIME_PACKAGES,
        generate_files,
        main,
        runtime_files,
        runtime_root,
        shipped_root,
    )
    from aiorobo.codegen._specs import top_level_specs

__all__ = [
    "RUNTIME_PACKAGES",
    "build_classes",
    "generate_files",
    "main",
    "runtime_files",
    "runtime_root",
    "shipped_root",
    "top_level_specs",
]

#: where each public name lives; imported on first use, so that generated code importing
#: :mod:`aiorobo.codegen.runtime` does not load the generator
_HOMES = {
    "RUNTIME_PACKAGES": "_generate",
    "build_classes": "_build",
    "generate_files": "_generate",
    "main": "_generate",
    "runtime_files": "_generate",
    "runtime_root": "_generate",
    "shipped_root": "_generate",
    "top_level_specs": "_specs",
}


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
