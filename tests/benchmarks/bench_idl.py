"""aiorobo.idl parsing and RIHS01 hashing against rosbags (measured in the same run).

Run: python tests/benchmarks/bench_idl.py
Workload: every .msg file under interfaces/ parsed from text, then the RIHS01 hash of every
parsed type (rosbags parses only .msg, so the comparison uses those). Fresh objects per round,
so no cache survives between rounds. Ratio = rosbags time / aiorobo time (> 1: aiorobo faster).
Also prints the full-tree figure: all 215 files (.msg/.srv/.action) loaded from disk and every
type hashed (derived types included).
"""

from __future__ import annotations

import timeit
from pathlib import Path

from rosbags.typesys.msg import get_types_from_msg
from rosbags.typesys.store import Typestore

from aiorobo.idl import InterfaceSet, load_tree, parse_message

ROOT = Path(__file__).resolve().parents[2] / "interfaces"
# rosbags cannot parse wstring (it reads it as a nested type), so both sides skip WString.
MSGS = [
    (f"{p.parent.parent.name}/msg/{p.stem}", p.read_text())
    for p in sorted(ROOT.rglob("*.msg"))
    if "wstring" not in p.read_text()
]


def aiorobo_msgs() -> None:
    interfaces = InterfaceSet(parse_message(text, name) for name, text in MSGS)
    for name, _ in MSGS:
        interfaces.type_hash(name)


def rosbags_msgs() -> None:
    store = Typestore()
    types = {}
    for name, text in MSGS:
        types.update(get_types_from_msg(text, name))
    store.register(types)
    for name, _ in MSGS:
        store.hash_rihs01(name)


def aiorobo_tree() -> None:
    interfaces = load_tree(ROOT)
    for name in interfaces:
        interfaces.type_hash(name)


def best_ms(func: object, repeat: int = 5) -> float:
    assert callable(func)
    return min(timeit.repeat(func, number=1, repeat=repeat)) * 1e3


def main() -> None:
    ours = best_ms(aiorobo_msgs)
    theirs = best_ms(rosbags_msgs, repeat=3)
    tree = best_ms(aiorobo_tree)
    count = len(load_tree(ROOT))
    print(f"{len(MSGS)} .msg files, parse + hash every type:")
    print(f"  aiorobo {ours:8.1f} ms   rosbags {theirs:8.1f} ms   ratio {theirs / ours:5.1f}x")
    print(f"full tree (215 files from disk, {count} types hashed): {tree:.1f} ms")


if __name__ == "__main__":
    main()
