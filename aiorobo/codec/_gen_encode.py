"""Generate a specialized little-endian CDR encoder for one message class.

The generated function collects byte parts (in locals, or in a list once a loop comes) and
returns their ``b"".join``: runs of fixed-size primitives become one precompiled
``struct.Struct.pack`` (a run-time pad picks the struct from a table), strings are added as
their UTF-8 bytes, and numeric arrays as the arrays themselves (their buffer), so a large array
costs exactly one memcpy (the join). Where the payload's CDR offset and the array's address
differ mod 16 (a fresh numpy array in an Image: offset 52), that memcpy runs ~15% slower than
an equally aligned one on x86; no encoder can avoid it. Anything unexpected (a list where an
array belongs, a wrong dtype, a bound exceeded) raises ``Slow``; the caller then runs the
checking encoder, which either accepts the value or raises a precise EncodeError.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

import numpy as np

from aiorobo.idl._spec import ArrayKind

from ._emit import START, Emitter, Know, meet
from ._plan import FieldPlan, Kind, MessagePlan

__all__ = ["Slow", "build_encoder"]


class Slow(Exception):
    """Raised by generated encoders: take the checking path."""


def _wstring_bytes(text: str) -> bytes:
    units = np.frombuffer(text.encode("utf-16-le"), "<u2")
    return len(units).to_bytes(4, "little") + units.astype("<u4").tobytes()


_ZEROS = tuple(bytes(i) for i in range(72))


class _Enc(Emitter):
    """Emits encoder code; see the module docstring. Position = ``pos`` + ``k`` (static)."""

    def __init__(self, ns: dict[str, Any], counter: list[int], know: Know, pos: bool) -> None:
        super().__init__(ns, counter)
        self.know = know
        self.k = 0
        self.pos_defined = pos
        self.header = False
        self.zeros = 0  # leading zero bytes of the pending run
        self.dyn: str | None = None  # name of the one run-time pad inside the pending run
        self.dyn_align = 1
        self.dyn_at = 0  # where that pad goes: before ``fmt[dyn_at]``
        self.fmt: list[str] = []
        self.args: list[str] = []
        self.float32_args: list[str] = []
        #: Names of the parts so far while the code is straight (no loop yet); None after that:
        #: parts then go to the ``parts`` list through ``ap``.
        self.named: list[str] | None = None

    def put(self, expr: str) -> None:
        """Emit one part of the output (``bytes`` or a buffer)."""
        if self.named is None:
            self.line(f"ap({expr})")
        elif expr.isidentifier():
            self.named.append(expr)
        else:
            q = self.fresh("q")
            self.line(f"{q} = {expr}")
            self.named.append(q)

    def to_list(self) -> None:
        """From here on, parts go to the ``parts`` list (before the first loop)."""
        if self.named is not None:
            self.line(f"parts = [{', '.join(self.named)}]")
            self.line("ap = parts.append")
            self.named = None

    # -- runs ------------------------------------------------------------------------------
    def _advance(self, size: int) -> None:
        self.k += size
        self.know = self.know.advance(size)

    def pad_static(self, n: int) -> None:
        if n:
            if not self.fmt and not self.header and self.dyn is None:
                self.zeros += n
            else:
                self.fmt.append(f"{n}x")
            self._advance(n)

    def align(self, size: int) -> None:
        pad = self.know.static_pad(size)
        if pad is not None:
            self.pad_static(pad)
            return
        if self.dyn is not None:
            self.flush()
        # The pad depends only on the position, known here: it joins the pending run (whose
        # struct is then picked from a table by the pad) instead of ending it.
        d = self.fresh("d")
        self.line(f"{d} = -(pos + {self.k}) & {size - 1}")
        self.line(f"pos += {self.k} + {d}")
        self.k = 0
        self.dyn, self.dyn_align, self.dyn_at = d, size, len(self.fmt)
        self.know = Know(size, 0)

    def value(self, code: str, size: int, expr: str) -> None:
        self.align(size)
        if code == "f":
            # Packing a NaN as float32 quiets a signalling one: flush() sends a run holding a
            # NaN to the checking encoder, which keeps its bits.
            var = self.fresh("f")
            self.line(f"{var} = {expr}")
            self.float32_args.append(var)
            expr = var
        self.fmt.append(code)
        self.args.append(expr)
        self._advance(size)

    def flush(self) -> None:
        if self.float32_args:
            nan = " or ".join(f"{v} != {v}" for v in self.float32_args)
            self.line(f"if {nan}: raise Slow")
            self.float32_args = []
        fmt = "".join(self.fmt)
        args = ", ".join(self.args)
        head = "xBxx" if self.header else ""
        zeros = "x" * self.zeros
        lead = "1, " if head else ""
        if self.dyn is not None:
            if fmt or head:
                before, after = "".join(self.fmt[: self.dyn_at]), "".join(self.fmt[self.dyn_at :])
                table = tuple(
                    self.ns[self.struct("<" + head + zeros + before + "x" * d + after)]
                    for d in range(self.dyn_align)
                )
                self.put(f"{self.const('T', table)}[{self.dyn}].pack({lead}{args})")
            else:
                self.put(f"_Z[{self.zeros} + {self.dyn}]")
        elif fmt or head:
            self.put(f"{self.struct('<' + head + zeros + fmt)}.pack({lead}{args})")
        elif self.zeros:
            self.put(f"_Z[{self.zeros}]")
        self.header = False
        self.zeros = 0
        self.dyn = None
        self.fmt, self.args = [], []

    def sync(self, extra: str = "") -> None:
        """Fold the static offset (plus a run-time size) into ``pos``."""
        total = f"{self.k}{' + ' + extra if extra else ''}"
        if self.pos_defined:
            if total != "0":
                self.line(f"pos += {total}")
        else:
            self.line(f"pos = {total}")
            self.pos_defined = True
        self.k = 0

    def part(self, expr: str, size_expr: str | None, static_size: int = 0) -> None:
        """Append a buffer whose size is static (``static_size``) or given at run time."""
        self.flush()
        self.put(expr)
        if size_expr is None:
            self._advance(static_size)
        else:
            self.sync(size_expr)

    # -- fields ----------------------------------------------------------------------------
    def message(self, plan: MessagePlan, expr: str) -> None:
        if plan.empty:
            self.pad_static(1)
            return
        if len(plan.fields) == 1:
            fld = plan.fields[0]
            self.field(fld, f"{expr}.{fld.attr}")
            return
        # Field values are read from the instance dict: a subscript is cheaper than pydantic's
        # attribute lookup (a message class has __getattr__, so attribute reads are generic).
        values = self.fresh("o")
        self.line(f"{values} = {expr}.__dict__")
        for fld in plan.fields:
            self.field(fld, f"{values}[{fld.attr!r}]")

    def field(self, fld: FieldPlan, expr: str) -> None:
        if fld.array is ArrayKind.SCALAR:
            self.element(fld, expr)
        elif fld.kind is Kind.PRIMITIVE:
            self.prim_array(fld, expr)
        else:
            self.list_field(fld, expr)

    def element(self, fld: FieldPlan, expr: str) -> None:
        if fld.kind is Kind.PRIMITIVE:
            assert fld.prim is not None
            self.value(fld.prim.code, fld.prim.size, expr)
        elif fld.kind is Kind.STRING:
            self.string(fld.string_bound, expr)
        elif fld.kind is Kind.WSTRING:
            self.align(4)
            w = self.fresh("w")
            self.line(f"{w} = _wstr({expr})")
            if fld.string_bound is not None:  # the count of UTF-16 code units
                self.line(f"if len({w}) > {4 + 4 * fld.string_bound}: raise Slow")
            self.part(w, f"len({w})")
            self.know = Know(4, 0)
        else:
            assert fld.nested is not None
            if fld.nested.empty:
                self.pad_static(1)
                return
            self.message(fld.nested, expr)

    def string(self, bound: int | None, expr: str) -> None:
        b, n = self.fresh("b"), self.fresh("n")
        self.line(f"{b} = {expr}.encode()")
        self.line(f"{n} = len({b})")
        if bound is not None:  # in UTF-8 bytes, as the wire counts
            self.line(f"if {n} > {bound}: raise Slow")
        self.value("I", 4, f"{n} + 1")
        self.part(b, n)
        self.know = Know(1, 0)
        self.pad_static(1)  # the NUL

    def _count_check(self, fld: FieldPlan, n: str) -> None:
        if fld.array is ArrayKind.FIXED:
            self.line(f"if {n} != {fld.array_size}: raise Slow")
        elif fld.array is ArrayKind.BOUNDED:
            self.line(f"if {n} > {fld.array_size}: raise Slow")

    def prim_array(self, fld: FieldPlan, expr: str) -> None:
        prim = fld.prim
        assert prim is not None
        a, n = self.fresh("a"), self.fresh("n")
        dt = self.const("DT", prim.dtype)
        self.line(f"{a} = {expr}")
        self.line(f"if {a}.dtype is not {dt} or {a}.ndim != 1: raise Slow")
        self.line(f"{n} = len({a})")
        self._count_check(fld, n)
        if fld.array is ArrayKind.FIXED:
            assert fld.array_size is not None
            self.align(prim.size)
            self.part(a, None, fld.array_size * prim.size)
            return
        self.value("I", 4, n)
        after_count = self.know
        pad = self.know.static_pad(prim.size)
        if pad == 0:
            self.part(a, f"{n} * {prim.size}" if prim.size > 1 else n)
            self.know = after_count.advance_multiple(prim.size)
            return
        self.flush()
        d = self.fresh("d")
        if pad is None:
            self.line(f"{d} = (-(pos + {self.k}) & {prim.size - 1}) if {n} else 0")
        else:
            self.line(f"{d} = {pad} if {n} else 0")
        self.put(f"_Z[{d}]")
        self.put(a)
        self.sync(f"{d} + {n} * {prim.size}")
        self.know = meet(after_count, Know(prim.size, 0))

    def list_field(self, fld: FieldPlan, expr: str) -> None:
        lst, n = self.fresh("L"), self.fresh("n")
        self.line(f"{lst} = {expr}")
        self.line(f"{n} = len({lst})")
        self._count_check(fld, n)
        if fld.is_sequence:
            self.value("I", 4, n)
        self.flush()
        self.sync()
        item = self.fresh("e")
        entry = self.know
        while True:
            body = _Enc(self.ns, self._counter, entry, True)
            body.depth = self.depth + 1
            body.element(fld, item)
            body.flush()
            body.sync()
            nxt = meet(entry, body.know)
            if nxt == entry:
                break
            entry = nxt
        self.to_list()
        self.line(f"for {item} in {lst}:")
        self.lines.extend(body.lines)
        self.know = entry


_POS_UPDATE = re.compile(r"    pos \+?= ")
_POS_READ = re.compile(r"\bpos\b")


def _drop_final_position_updates(lines: list[str]) -> None:
    """Remove the trailing ``pos = ...`` / ``pos += ...`` lines that nothing reads afterwards."""
    i = len(lines) - 1
    while i >= 0 and not _POS_READ.search(lines[i]):
        i -= 1
    while i >= 0 and _POS_UPDATE.match(lines[i]):  # at the top level only (loops repeat)
        del lines[i]
        i -= 1
        while i >= 0 and not _POS_READ.search(lines[i]):
            i -= 1


def build_encoder(plan: MessagePlan) -> tuple[Callable[[Any], bytes], str]:
    """Compile the encoder of ``plan``: ``encode(msg) -> bytes`` (header included); and source."""
    ns: dict[str, Any] = {"Slow": Slow, "_Z": _ZEROS, "_wstr": _wstring_bytes}
    enc = _Enc(ns, [0], START, False)
    enc.header = True
    enc.named = []
    enc.message(plan, "msg")
    enc.flush()
    _drop_final_position_updates(enc.lines)
    if enc.named is None:
        enc.line("return b''.join(parts)")
    elif len(enc.named) == 1:
        enc.line(f"return {enc.named[0]}")
    else:
        enc.line(f"return b''.join(({', '.join(enc.named)}))")
    name = "encode_" + plan.name.replace("/", "_")
    source = f"def {name}(msg):\n" + "\n".join(enc.lines) + "\n"
    code = compile(source, f"<aiorobo.codec encoder {plan.name}>", "exec")
    exec(code, ns)
    func: Callable[[Any], bytes] = ns[name]
    return func, source
