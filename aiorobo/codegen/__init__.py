"""Specs -> Python message classes: generated files, or classes built at runtime.

- :func:`main` is ``python -m aiorobo.codegen [--check] [SRC_ROOT] [--out OUT]`` (and
  ``aiorobo interface generate``): it regenerates the shipped ``interfaces/`` tree, or writes a
  user's interface packages; ``--check`` only reports stale files (for CI);
- :func:`generate_files` returns the generated sources without writing them;
- :func:`build_classes` builds the same classes at runtime, without writing files;
- :func:`shipped_root` is the folder of the shipped ``interfaces`` package.

Inside: ``_specs`` (spec-set helpers), ``_render`` (one module's source), ``_generate`` (files
and the command line), ``_build`` (runtime classes).
"""

from __future__ import annotations

from aiorobo.codegen._build import build_classes
from aiorobo.codegen._generate import generate_files, main, shipped_root
from aiorobo.codegen._specs import top_level_specs

__all__ = ["build_classes", "generate_files", "main", "shipped_root", "top_level_specs"]
