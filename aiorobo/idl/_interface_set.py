"""InterfaceSet: every parsed type by canonical name, derived types included; cached hashes."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping

from aiorobo._errors import InterfaceError

from ._hashing import Lookup, Spec, TypeHasher
from ._names import display_name
from ._spec import ActionSpec, Field, MessageSpec, ServiceSpec

__all__ = ["InterfaceSet", "check_acyclic", "type_description_json", "type_hash"]


def _parts(spec: Spec) -> Iterator[Spec]:
    """The spec and every type derived from it (services of actions included)."""
    yield spec
    if isinstance(spec, ServiceSpec):
        yield from spec.messages()
    elif isinstance(spec, ActionSpec):
        yield spec.goal
        yield spec.result
        yield spec.feedback
        yield from _parts(spec.send_goal)
        yield from _parts(spec.get_result)
        yield spec.feedback_message


class InterfaceSet(Mapping[str, Spec]):
    """A mapping from canonical names to specs: messages, services and actions, each derived
    type (``pkg/srv/X_Request``, ``pkg/action/X_SendGoal``, ``..._SendGoal_Event``...) also
    under its own name.

    It is also a lookup callable (``interfaces("std_msgs/msg/String")``, raising
    InterfaceError for an unknown name) and caches type hashes.
    """

    def __init__(self, specs: Iterable[Spec] = ()) -> None:
        self._specs: dict[str, Spec] = {}
        self._top: set[str] = set()
        self._hasher = TypeHasher(self._specs)
        self.update(specs)

    def add(self, spec: Spec) -> None:
        """Add a message, service or action with all of its derived types.

        InterfaceError when a name is already defined differently (an equal spec is ignored).
        """
        parts = list(_parts(spec))
        for part in parts:
            known = self._specs.get(part.name)
            if known is not None and known != part:
                raise InterfaceError(
                    f"{part.name} is defined twice ({known.path or '<string>'} and "
                    f"{part.path or '<string>'})",
                    path=part.path,
                )
        for part in parts:
            self._specs.setdefault(part.name, part)
        self._top.add(spec.name)

    def update(self, specs: Iterable[Spec]) -> None:
        """Add several specs (or every top-level spec of another InterfaceSet)."""
        if isinstance(specs, InterfaceSet):
            specs = [specs._specs[name] for name in specs._specs if name in specs._top]
        for spec in specs:
            self.add(spec)

    def __getitem__(self, name: str) -> Spec:
        return self._specs[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def __call__(self, name: str) -> Spec:
        """The spec of ``name``; InterfaceError when it is unknown."""
        spec = self._specs.get(name)
        if spec is None:
            raise InterfaceError(f"unknown type {name}")
        return spec

    def __repr__(self) -> str:
        return f"<InterfaceSet of {len(self._specs)} types>"

    def messages(self, *, derived: bool = True) -> list[MessageSpec]:
        """Every message spec (with ``derived=False``, only those of .msg files)."""
        return [
            s
            for n, s in self._specs.items()
            if isinstance(s, MessageSpec) and (derived or n in self._top)
        ]

    def services(self, *, derived: bool = True) -> list[ServiceSpec]:
        """Every service spec (with ``derived=False``, not the SendGoal/GetResult of actions)."""
        return [
            s
            for n, s in self._specs.items()
            if isinstance(s, ServiceSpec) and (derived or n in self._top)
        ]

    def actions(self) -> list[ActionSpec]:
        """Every action spec."""
        return [s for s in self._specs.values() if isinstance(s, ActionSpec)]

    def _check_field(self, spec: MessageSpec, f: Field) -> None:
        target = self._specs.get(f.type.base)
        if isinstance(target, MessageSpec):
            return
        name = display_name(f.type.base)
        if target is not None:
            problem = f"{name} is a {type(target).__name__[:-4].lower()}, not a message"
        else:
            package = f.type.base.split("/", 1)[0]
            loaded = any(key.startswith(package + "/") for key in self._specs)
            hint = "" if loaded else f" (package {package!r} is not loaded)"
            problem = f"unknown type {name}{hint}"
        raise InterfaceError(
            f"{problem}: field {f.name!r} of {spec.name}",
            path=spec.path,
            line=f.line or None,
            column=f.column or None,
        )

    def resolve(self) -> InterfaceSet:
        """Check that every nested reference names a known message and that no type contains
        itself; InterfaceError naming file:line:column of the bad field. Returns ``self``."""
        messages = self.messages()
        for spec in messages:
            for f in spec.fields:
                if not f.type.is_primitive:
                    self._check_field(spec, f)
        check_acyclic(self._specs)
        return self

    def type_hash(self, name: str) -> str:
        """The RIHS01 hash of a message, service or action name (cached)."""
        return self._hasher.type_hash(name)

    def type_description_json(self, name: str) -> str:
        """The JSON text the RIHS01 hash of ``name`` is computed from."""
        return self._hasher.description_json(name)


def check_acyclic(specs: Mapping[str, Spec]) -> None:
    """Refuse a message that contains itself, directly or through other messages of ``specs``.

    ROS 2's parser accepts such definitions (``Tree[] children`` inside ``Tree``), but its C
    and C++ generators cannot build them (a struct cannot hold a sequence of a type still
    being defined), so no ROS 2 program can exchange one; aiorobo refuses them too, with an
    InterfaceError at the field that closes the cycle. References to types outside ``specs``
    are not followed (known types cannot refer back to new ones).
    """
    done: set[str] = set()
    for root in specs.values():
        if isinstance(root, MessageSpec) and root.name not in done:
            _check_from(root, specs, done)


def _check_from(root: MessageSpec, specs: Mapping[str, Spec], done: set[str]) -> None:
    path: list[tuple[MessageSpec, Iterator[Field]]] = [(root, iter(root.fields))]
    active = [root.name]
    while path:
        spec, fields = path[-1]
        for f in fields:
            base = f.type.base
            child = specs.get(base)
            if f.type.is_primitive or base in done or not isinstance(child, MessageSpec):
                continue
            if base in active:
                cycle = " -> ".join(display_name(n) for n in [*active[active.index(base) :], base])
                raise InterfaceError(
                    f"recursive message: {cycle} (field {f.name!r} of {display_name(spec.name)});"
                    " ROS 2's C and C++ generators cannot build a type that contains itself, "
                    "so no ROS 2 program can exchange it",
                    path=spec.path,
                    line=f.line or None,
                    column=f.column or None,
                )
            path.append((child, iter(child.fields)))
            active.append(base)
            break
        else:
            path.pop()
            active.pop()
            done.add(spec.name)


def _hasher(lookup: Lookup) -> TypeHasher:
    if isinstance(lookup, InterfaceSet):
        return lookup._hasher
    return TypeHasher(lookup)


def type_hash(name: str, lookup: Lookup) -> str:
    """The RIHS01 hash (``"RIHS01_<64 hex>"``) of a message, service or action.

    ``lookup`` maps canonical names to specs (a callable or a mapping; an InterfaceSet
    caches). InterfaceError when a referenced type is unknown.
    """
    return _hasher(lookup).type_hash(name)


def type_description_json(name: str, lookup: Lookup) -> str:
    """The exact JSON text whose SHA-256 is the RIHS01 hash of ``name``."""
    return _hasher(lookup).description_json(name)
