"""Generate a specialized little-endian CDR decoder for one message class.

The generated function reads runs of fixed-size primitives with one precompiled
``struct.Struct.unpack_from``, decodes strings straight from slices, returns numeric arrays as
zero-copy ``np.frombuffer`` views (from a slice when a view would be misaligned in memory, as
8-byte elements from ``bytes`` always are) and
builds sealed messages bottom-up the way ``cls._sealed_factory()`` does, inline (allocate, set
the fields, set the seal: no call per nested message), once the whole buffer was read and
checked. It does not explain failures: any
exception it raises (``Bad``, ``struct.error``, ``IndexError``, ``UnicodeDecodeError``...)
makes the caller rerun the checking reader, which raises the precise DecodeError. Counts are
checked against the bytes left before any loop or allocation.
"""

from __future__ import annotations

import codecs
import struct
from collections.abc import Callable
from typing import Any

import numpy as np

from aiorobo.idl._spec import ArrayKind

from ._emit import START, Emitter, Know, meet
from ._plan import FieldPlan, Kind, MessagePlan

__all__ = ["Bad", "build_decoder"]


class Bad(Exception):
    """Raised by generated decoders: the bytes are wrong; the checking reader will say why."""


_U32 = struct.Struct("<I")


def _wstring_at(buf: Any, at: int) -> tuple[str, int]:
    """Decode a little-endian wstring at offset ``at`` (its aligned count); return (text, end)."""
    n = _U32.unpack_from(buf, at)[0]
    units = np.frombuffer(buf, "<u4", n, at + 4)
    if n and int(units.max()) > 0xFFFF:
        raise Bad
    return units.astype("<u2").tobytes().decode("utf-16-le"), at + 4 + 4 * n


class _Dec(Emitter):
    """Emits decoder code. Buffer offset = ``pos`` + ``k`` (``pos`` is 4 until first set)."""

    def __init__(
        self, ns: dict[str, Any], counter: list[int], know: Know, pos: bool, view: bool
    ) -> None:
        super().__init__(ns, counter)
        self.know = know
        self.k = 0
        self.pos_defined = pos
        self.view = view  # the input is a memoryview (no .decode on slices)
        self.fmt: list[str] = []
        self.vars: list[str] = []
        self.float32_vars: list[str] = []
        self.run_k = 0
        #: the statements that build the messages read so far (emitted after the reads)
        self.builds: list[str] = []
        #: fixed arrays of 8-byte elements read from bytes, not emitted yet: (variable, dtype
        #: name, count, offset ``k`` from the current ``pos``) (see :meth:`emit_arrays`)
        self.arrays: list[tuple[str, str, int, int]] = []
        #: the arrays of message fields to make read-only before the messages are built
        self.to_freeze: list[str] = []
        #: the arrays already read-only when made (views of one read-only block)
        self.frozen: set[str] = set()

    def off(self, k: int | None = None) -> str:
        k = self.k if k is None else k
        if not self.pos_defined:
            return str(4 + k)
        return f"pos + {k}" if k else "pos"

    def _advance(self, size: int) -> None:
        self.k += size
        self.know = self.know.advance(size)

    def align(self, size: int) -> None:
        pad = self.know.static_pad(size)
        if pad is not None:
            self.skip(pad)
            return
        self.flush()
        self.emit_arrays()
        if size == 8:
            self.line(f"pos = ((pos + {self.k + 3}) & -8) + 4")
        else:
            self.line(f"pos = (pos + {self.k + size - 1}) & -{size}")
        self.k = 0
        self.know = Know(size, 0)

    def skip(self, n: int) -> None:
        """Pass ``n`` bytes that carry no value (padding, an empty message's dummy byte)."""
        if n and self.fmt:
            self.fmt.append(f"{n}x")
        self._advance(n)

    def value(self, code: str, size: int) -> str:
        self.align(size)
        if not self.fmt:
            self.run_k = self.k
        var = self.fresh("v")
        self.fmt.append(code)
        self.vars.append(var)
        if code == "f":
            self.float32_vars.append(var)
        self._advance(size)
        return var

    def flush(self) -> None:
        if self.vars:
            s = self.struct("<" + "".join(self.fmt))
            targets = ", ".join(self.vars)
            self.line(f"{targets}, = {s}.unpack_from(buf, {self.off(self.run_k)})")
        if self.float32_vars:
            # float -> double conversion quiets a signalling NaN: let the checking reader,
            # which keeps a float32 NaN's bits, decode such a message.
            nan = " or ".join(f"{v} != {v}" for v in self.float32_vars)
            self.line(f"if {nan}: raise Bad")
        self.fmt, self.vars, self.float32_vars = [], [], []

    def sync(self, expr: str | None = None) -> None:
        """Set ``pos`` to the current offset (or to ``expr``)."""
        self.emit_arrays()
        self.line(f"pos = {expr if expr is not None else self.off()}")
        self.pos_defined = True
        self.k = 0

    # -- fields ----------------------------------------------------------------------------
    def message(self, plan: MessagePlan) -> str:
        if plan.parts is None:  # the class's own constructor, looked up once, here
            make = self.const("K", plan.constructor)
            if plan.empty:
                self.skip(1)
                return f"{make}({{}})"
            items = ", ".join(f"{fld.name!r}: {self.field(fld)}" for fld in plan.fields)
            return f"{make}({{{items}}})"
        allocate, set_fields, set_seal, mark, sealed_list, arrays, lists = plan.parts
        self.ns.update(_new=allocate, _sd=set_fields, _sp=set_seal, _SEAL=mark, _SL=sealed_list)
        if plan.empty:
            self.skip(1)
        values = []
        for fld in plan.fields:
            expr = self.field(fld)
            if fld.name in arrays:  # what the sealed factory does, here (see emit_builds)
                self.to_freeze.append(expr)
            elif fld.name in lists:
                expr = f"_SL({expr})"
            values.append(f"{fld.name!r}: {expr}")
        m, cls = self.fresh("m"), self.const("C", plan.cls)
        self.builds.append(f"{m} = _new({cls}); _sd({m}, {{{', '.join(values)}}}); _sp({m}, _SEAL)")
        return m

    def emit_arrays(self) -> None:
        """Emit the pending fixed 8-byte arrays (before ``pos`` changes): one from a slice of
        its own; several of one dtype, views of one array over a slice spanning them all (made
        read-only once, so that the views are); several of mixed dtypes, each its own array
        over one shared slice (8-byte elements keep their alignment within it). A misaligned
        slice is copied."""
        pending, self.arrays = self.arrays, []
        if len(pending) == 1:
            a, dt, count, k = pending[0]
            self.line(f"{a} = _fb(buf[{self.off(k)}:{self.off(k + count * 8)}], {dt}, {count})")
            self.line(f"if not {a}.flags.aligned: {a} = {a}.copy()")
        elif pending and len({dt for _, dt, _, _ in pending}) == 1:  # in increasing offsets
            start, end, dt = pending[0][3], pending[-1][3] + pending[-1][2] * 8, pending[0][1]
            whole = self.fresh("w")
            span = f"buf[{self.off(start)}:{self.off(end)}]"
            self.line(f"{whole} = _fb({span}, {dt}, {(end - start) // 8})")
            self.line(f"if not {whole}.flags.aligned: {whole} = {whole}.copy()")
            self.line(f"if {whole}.flags.writeable: {whole}.flags.writeable = False")
            for a, _, count, k in pending:
                first = (k - start) // 8
                self.line(f"{a} = {whole}[{first}:{first + count}]")
                self.frozen.add(a)
        elif pending:
            start, end = pending[0][3], pending[-1][3] + pending[-1][2] * 8
            block = self.fresh("b")
            self.line(f"{block} = buf[{self.off(start)}:{self.off(end)}]")
            for a, dt, count, k in pending:
                self.line(f"{a} = _fb({block}, {dt}, {count}, {k - start})")
            copies = "; ".join(f"{a} = {a}.copy()" for a, *_ in pending)
            self.line(f"if not {pending[0][0]}.flags.aligned: {copies}")

    def emit_builds(self) -> None:
        """Emit the statements that build the messages read so far (their reads are done),
        after making their arrays read-only (those not read-only already)."""
        for a in self.to_freeze:
            if a not in self.frozen:
                self.line(f"if {a}.flags.writeable: {a}.flags.writeable = False")
        self.to_freeze = []
        for build in self.builds:
            self.line(build)
        self.builds = []

    def field(self, fld: FieldPlan) -> str:
        if fld.array is ArrayKind.SCALAR:
            return self.element(fld)
        if fld.kind is Kind.PRIMITIVE:
            return self.prim_array(fld)
        return self.list_field(fld)

    def element(self, fld: FieldPlan) -> str:
        if fld.kind is Kind.PRIMITIVE:
            assert fld.prim is not None
            if fld.prim.name == "bool":
                return f"_B[{self.value('B', 1)}]"
            return self.value(fld.prim.code, fld.prim.size)
        if fld.kind is Kind.STRING:
            return self.string(fld.string_bound)
        if fld.kind is Kind.WSTRING:
            self.align(4)
            self.flush()
            w = self.fresh("w")
            self.emit_arrays()
            self.line(f"{w}, pos = _wstr(buf, {self.off()})")
            self.pos_defined, self.k, self.know = True, 0, Know(4, 0)
            if fld.string_bound is not None:  # in UTF-16 code units, as the wire counts
                self.line(f"if len({w}.encode('utf-16-le')) > {2 * fld.string_bound}: raise Bad")
            return w
        assert fld.nested is not None
        return self.message(fld.nested)

    def _bound(self, var: str, bound: int | None) -> None:
        if bound is not None:
            self.line(f"if len({var}) > {bound}: raise Bad")

    def string(self, bound: int | None) -> str:
        n = self.value("I", 4)
        self.flush()
        p, e, s = self.fresh("p"), self.fresh("e"), self.fresh("s")
        self.line(f"{p} = {self.off()}")
        self.line(f"{e} = {p} + {n} - 1")
        self.line(f"if buf[{e}]: raise Bad")
        if bound is not None:  # in UTF-8 bytes (the count includes the NUL)
            self.line(f"if {n} > {bound + 1}: raise Bad")
        if self.view:
            self.line(f"{s} = _u8(buf[{p}:{e}], None, True)[0]")
        else:
            self.line(f"{s} = buf[{p}:{e}].decode()")
        self.sync(f"{e} + 1")
        self.know = Know(1, 0)
        return s

    def _array_at(self, fld: FieldPlan, count: str, offset: str) -> str:
        prim = fld.prim
        assert prim is not None
        a = self.fresh("a")
        if prim.name == "bool":
            self.line(f"{a} = _fb(buf, _U1, {count}, {offset})")
            self.line(f"if {count} and {a}.max() > 1: raise Bad")
            self.line(f"{a} = {a}.view(_BOOL)")
        else:
            dt = self.const("DT", prim.dtype)
            piece = f"buf[{offset}:({offset}) + ({count}) * {prim.size}]"
            if prim.size == 8 and not self.view:
                # From bytes, CDR puts 8-byte elements 4 bytes off an 8-byte boundary (the
                # header) of a buffer CPython aligns: a view would be misaligned, so take a
                # slice at once (a new, aligned buffer; cheaper than copying the array); the
                # fixed arrays of a run without a variable-length field between them share
                # one slice (emit_arrays)
                if count.isdigit():  # a fixed array, at offset ``pos`` + k
                    self.arrays.append((a, dt, int(count), self.k))
                    return a
                self.line(f"{a} = _fb({piece}, {dt}, {count})")
                self.line(f"if not {a}.flags.aligned: {a} = {a}.copy()")
                return a
            self.line(f"{a} = _fb(buf, {dt}, {count}, {offset})")
            if prim.size > 1 and self.view:
                self.line(f"if not {a}.flags.aligned: {a} = {a}.copy()")
            elif prim.size > 1:  # from bytes: a slice is a new, aligned buffer (see above)
                self.line(f"if not {a}.flags.aligned:")
                self.line(f"    {a} = _fb({piece}, {dt}, {count})")
                self.line(f"    if not {a}.flags.aligned: {a} = {a}.copy()")
        return a

    def prim_array(self, fld: FieldPlan) -> str:
        prim = fld.prim
        assert prim is not None
        if fld.array is ArrayKind.FIXED:
            assert fld.array_size is not None
            self.align(prim.size)
            if prim.size == 8 and not self.view:
                # made later, from its static offset (emit_arrays): the run of fixed-size
                # values goes on past it, its bytes padding in the struct format
                a = self._array_at(fld, str(fld.array_size), self.off())
                self.skip(fld.array_size * 8)
                return a
            self.flush()
            a = self._array_at(fld, str(fld.array_size), self.off())
            self._advance(fld.array_size * prim.size)
            return a
        n = self.value("I", 4)
        self.flush()
        self._bound(n, fld.array_size if fld.array is ArrayKind.BOUNDED else None)
        after_count = self.know
        p = self.fresh("p")
        self.line(f"{p} = {self.off()}")
        pad = self.know.static_pad(prim.size)
        if pad != 0:
            if prim.size == 8:
                self.line(f"if {n}: {p} = (({p} + 3) & -8) + 4")
            else:
                self.line(f"if {n}: {p} = ({p} + {prim.size - 1}) & -{prim.size}")
            know = meet(after_count, Know(prim.size, 0))
        else:
            know = after_count.advance_multiple(prim.size)
        a = self._array_at(fld, n, p)
        self.sync(f"{p} + {n} * {prim.size}" if prim.size > 1 else f"{p} + {n}")
        self.know = know
        return a

    def list_field(self, fld: FieldPlan) -> str:
        if fld.array is ArrayKind.FIXED:
            n = str(fld.array_size)
        else:
            n = self.value("I", 4)
            self.flush()
            self._bound(n, fld.array_size if fld.array is ArrayKind.BOUNDED else None)
            self.line(f"if {n} * {fld.element_min_size()} > len(buf) - ({self.off()}): raise Bad")
        self.flush()
        self.sync()
        lst = self.fresh("L")
        self.line(f"{lst} = []")
        entry = self.know
        while True:
            body = _Dec(self.ns, self._counter, entry, True, self.view)
            body.depth = self.depth + 1
            expr = body.element(fld)
            body.flush()
            body.emit_arrays()
            body.emit_builds()
            body.line(f"{lst}.append({expr})")
            if body.k:
                body.sync()
            nxt = meet(entry, body.know)
            if nxt == entry:
                break
            entry = nxt
        self.line(f"for _ in range({n}):")
        self.lines.extend(body.lines)
        self.know = entry
        return lst


def build_decoder(plan: MessagePlan, *, view: bool) -> tuple[Callable[[Any], Any], str]:
    """Compile the decoder of ``plan``: ``decode(buf) -> sealed message``; and its source.

    ``buf`` holds the 4-byte header (already checked: little endian) and the body. ``view``
    selects the variant for memoryview input.
    """
    ns: dict[str, Any] = {
        "Bad": Bad,
        "_B": (False, True),
        "_fb": np.frombuffer,
        "_U1": np.dtype(np.uint8),
        "_BOOL": np.dtype(np.bool_),
        "_u8": codecs.utf_8_decode,
        "_wstr": _wstring_at,
    }
    dec = _Dec(ns, [0], START, False, view)
    expr = dec.message(plan)
    dec.flush()
    dec.emit_arrays()
    dec.line(f"if not 0 <= len(buf) - ({dec.off()}) <= 3: raise Bad")
    dec.emit_builds()  # built sealed, bottom-up
    dec.line(f"return {expr}")
    name = "decode_" + plan.name.replace("/", "_")
    source = f"def {name}(buf):\n" + "\n".join(dec.lines) + "\n"
    code = compile(source, f"<aiorobo.codec decoder {plan.name}>", "exec")
    exec(code, ns)
    func: Callable[[Any], Any] = ns[name]
    return func, source
