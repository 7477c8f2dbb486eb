"""Shared machinery of the code generators: source lines, constants, alignment knowledge.

The generators track, at generation time, what is known about the current CDR position
(relative to the byte after the header): ``pos ≡ res (mod mod)`` with ``mod`` in 1, 2, 4, 8.
While the position is fully known, padding is a constant; once a variable-length item passed,
padding is computed at run time.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any

__all__ = ["Emitter", "Know", "meet"]


@dataclass(frozen=True, slots=True)
class Know:
    """What is known about a position: ``position % mod == res``."""

    mod: int
    res: int

    def advance(self, size: int) -> Know:
        """Knowledge after ``size`` more bytes."""
        return Know(self.mod, (self.res + size) % self.mod)

    def static_pad(self, align: int) -> int | None:
        """The padding before an item aligned to ``align``, if known now."""
        if align <= self.mod:
            return -self.res % align
        return None

    def advance_multiple(self, size: int) -> Know:
        """Knowledge after an unknown multiple of ``size`` bytes (``size`` a power of 2)."""
        mod = min(self.mod, size & -size)
        return Know(mod, self.res % mod)


START = Know(8, 0)


def meet(a: Know, b: Know) -> Know:
    """The knowledge that holds in both situations ``a`` and ``b``."""
    mod = min(a.mod, b.mod)
    while mod > 1 and a.res % mod != b.res % mod:
        mod //= 2
    return Know(mod, a.res % mod)


class Emitter:
    """Source lines with indentation, fresh names and a namespace of constants."""

    def __init__(self, namespace: dict[str, Any], counter: list[int]) -> None:
        self.lines: list[str] = []
        self.depth = 1
        self.ns = namespace
        self._counter = counter

    def line(self, text: str) -> None:
        """Append one line at the current indentation."""
        self.lines.append("    " * self.depth + text)

    def fresh(self, stem: str) -> str:
        """A new unique local name."""
        self._counter[0] += 1
        return f"{stem}{self._counter[0]}"

    def const(self, stem: str, value: object) -> str:
        """A name bound to ``value`` in the generated module's namespace (reused if equal)."""
        known: dict[int, str] = self.ns.setdefault("__consts__", {})
        if id(value) not in known:
            name = self.fresh(stem)
            self.ns[name] = value
            known[id(value)] = name
        return known[id(value)]

    def struct(self, fmt: str) -> str:
        """The name of a precompiled ``struct.Struct(fmt)``."""
        key = f"_S_{fmt}"
        cache: dict[str, str] = self.ns.setdefault("__structs__", {})
        if key not in cache:
            name = self.fresh("S")
            self.ns[name] = struct.Struct(fmt)
            cache[key] = name
        return cache[key]
