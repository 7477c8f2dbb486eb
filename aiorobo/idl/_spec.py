"""Parsed interface specifications: the data the parser produces and everything else consumes.

These classes are plain frozen dataclasses (stdlib only). Names are always the canonical
three-part form: ``pkg/msg/Name``, ``pkg/srv/Name``, ``pkg/action/Name``; derived types carry
their suffix (``pkg/srv/AddTwoInts_Request``, ``pkg/action/Fibonacci_SendGoal_Request``...).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

__all__ = [
    "INT_RANGES",
    "PRIMITIVE_TYPES",
    "ActionSpec",
    "ArrayKind",
    "Constant",
    "Field",
    "FieldType",
    "MessageSpec",
    "ServiceSpec",
]

#: Every primitive type name of the .msg grammar, in the grammar's own spelling.
PRIMITIVE_TYPES: frozenset[str] = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
        "wstring",
    }
)


#: Inclusive value ranges of the integer primitives (``char`` and ``byte`` are 0..255).
INT_RANGES: dict[str, tuple[int, int]] = {
    "int8": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
    "char": (0, 255),
    "byte": (0, 255),
}


class ArrayKind(enum.Enum):
    """How a field repeats its element type."""

    SCALAR = "scalar"  #: ``T``
    FIXED = "fixed"  #: ``T[N]``: exactly N elements, no count on the wire
    BOUNDED = "bounded"  #: ``T[<=N]``: at most N elements
    UNBOUNDED = "unbounded"  #: ``T[]``


@dataclass(frozen=True, slots=True)
class FieldType:
    """The type of one field.

    ``base`` is a primitive name from :data:`PRIMITIVE_TYPES`, or the canonical name of a nested
    message (``"std_msgs/msg/Header"``). ``string_bound`` is N for ``string<=N``/``wstring<=N``
    (also as array elements). ``array_size`` is N for ``[N]`` and ``[<=N]``, else ``None``.
    """

    base: str
    array: ArrayKind = ArrayKind.SCALAR
    array_size: int | None = None
    string_bound: int | None = None

    @property
    def is_primitive(self) -> bool:
        """True when ``base`` is a primitive type (not a nested message)."""
        return self.base in PRIMITIVE_TYPES

    @property
    def is_array(self) -> bool:
        """True for fixed, bounded and unbounded arrays."""
        return self.array is not ArrayKind.SCALAR

    def element(self) -> FieldType:
        """The element type of an array (the type itself for a scalar)."""
        return FieldType(self.base, string_bound=self.string_bound)

    def __str__(self) -> str:
        base = self.base
        if not self.is_primitive:
            pkg, kind, name = base.split("/")
            if kind == "msg":  # .msg text writes pkg/Type; srv/action types keep three parts
                base = f"{pkg}/{name}"
        if self.string_bound is not None:
            base += f"<={self.string_bound}"
        if self.array is ArrayKind.FIXED:
            return f"{base}[{self.array_size}]"
        if self.array is ArrayKind.BOUNDED:
            return f"{base}[<={self.array_size}]"
        if self.array is ArrayKind.UNBOUNDED:
            return f"{base}[]"
        return base


@dataclass(frozen=True, slots=True)
class Field:
    """One field: ``type name [default]``.

    ``default`` is the parsed Python value (``None`` when the file gives none): ``bool``,
    ``int``, ``float``, ``str``, ``bytes`` (one byte, for ``byte``), or a tuple of those for
    arrays. ``default_text`` is the default exactly as written (``""`` when absent).
    """

    name: str
    type: FieldType
    default: object | None = None
    default_text: str = ""
    line: int = field(default=0, compare=False)
    column: int = field(default=0, compare=False)


@dataclass(frozen=True, slots=True)
class Constant:
    """One constant: ``type NAME=value``; ``type`` is a primitive name, ``value`` its value."""

    name: str
    type: str
    value: object
    value_text: str = ""


class _Named:
    """``package`` and ``short_name`` of a spec with a canonical ``name``."""

    __slots__ = ()
    name: str

    @property
    def package(self) -> str:
        """The package part of the name (``std_msgs``)."""
        return self.name.split("/", 1)[0]

    @property
    def short_name(self) -> str:
        """The last part of the name (``String``, ``AddTwoInts_Request``, ``Fibonacci``)."""
        return self.name.rsplit("/", 1)[-1]


@dataclass(frozen=True, slots=True)
class MessageSpec(_Named):
    """A message type: its canonical name, fields in declaration order, and constants.

    An empty message has ``fields == ()``; ``wire_fields`` adds ROS 2's synthetic
    ``uint8 structure_needs_at_least_one_member`` for it, as it appears on the wire and in hashes.
    ``source`` is the text the spec was parsed from (the file's own text, comments included),
    used for message definitions (MCAP schemas).
    """

    name: str
    fields: tuple[Field, ...] = ()
    constants: tuple[Constant, ...] = ()
    source: str = ""
    path: str | None = field(default=None, compare=False)

    @property
    def wire_fields(self) -> tuple[Field, ...]:
        """The fields as serialized and hashed (the synthetic dummy for an empty message)."""
        if self.fields:
            return self.fields
        return (Field("structure_needs_at_least_one_member", FieldType("uint8")),)

    def nested_names(self) -> tuple[str, ...]:
        """Canonical names of the message types this one refers to directly, in field order."""
        seen: dict[str, None] = {}
        for f in self.fields:
            if not f.type.is_primitive:
                seen.setdefault(f.type.base, None)
        return tuple(seen)


@dataclass(frozen=True, slots=True)
class ServiceSpec(_Named):
    """A service ``pkg/srv/Name`` with its Request, Response and implicit Event message."""

    name: str
    request: MessageSpec
    response: MessageSpec
    event: MessageSpec
    source: str = ""
    path: str | None = field(default=None, compare=False)

    def messages(self) -> tuple[MessageSpec, ...]:
        """The derived message types: Request, Response, Event."""
        return (self.request, self.response, self.event)


@dataclass(frozen=True, slots=True)
class ActionSpec(_Named):
    """An action ``pkg/action/Name`` and all of its derived types (rcl_action's layout)."""

    name: str
    goal: MessageSpec
    result: MessageSpec
    feedback: MessageSpec
    send_goal: ServiceSpec
    get_result: ServiceSpec
    feedback_message: MessageSpec
    source: str = ""
    path: str | None = field(default=None, compare=False)

    def messages(self) -> tuple[MessageSpec, ...]:
        """Every derived message type, services' Request/Response/Event included."""
        return (
            self.goal,
            self.result,
            self.feedback,
            *self.send_goal.messages(),
            *self.get_result.messages(),
            self.feedback_message,
        )
