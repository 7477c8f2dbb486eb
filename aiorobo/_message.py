"""The Message base class: validated pydantic models with numpy array fields and sealing.

Every ROS message type is a :class:`Message` subclass (the generated ``interfaces`` package, and
any user-written class). Fields validate on construction and on assignment. A message becomes
read-only with :meth:`Message._seal` (what publishing does): it, its nested messages, its arrays
and its lists refuse mutation, so one object can be delivered zero-copy to many subscribers.
"""

from __future__ import annotations

import copy
import typing
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import TYPE_CHECKING, Any, ClassVar, NoReturn

import numpy as np
from pydantic import BaseModel, ConfigDict

from aiorobo._errors import SealedMessageError
from aiorobo._message_fields import ArrayOf

if TYPE_CHECKING:
    from typing import Self

    from aiorobo.idl._spec import ActionSpec, MessageSpec, ServiceSpec

__all__ = ["Action", "Message", "SealedList", "Service", "sealed_factory"]

_SEALED_HINT = "use msg.model_copy() or build a new message to get a mutable one"
_object_setattr = object.__setattr__


class _SealedPrivate(dict[str, Any]):
    """Marks a sealed message: it replaces ``__pydantic_private__`` (keeping any private values).

    pydantic's copies rebuild that slot as a plain dict (or ``None``), so every copy of a sealed
    message is unsealed, and the check is one type comparison of an always-present slot.
    """

    __slots__ = ()


# Kinds of fields that sealing must visit.
_ARRAY, _NESTED, _VALUE_LIST, _MESSAGE_LIST = 0, 1, 2, 3


def _sealed_error(what: str) -> SealedMessageError:
    return SealedMessageError(
        f"{what}: this message is sealed (published, read-only); {_SEALED_HINT}"
    )


_SHARED_SEAL = _SealedPrivate()
_new = object.__new__
# pydantic's instance slots, set through their descriptors (faster than object.__setattr__)
_set_dict = BaseModel.__dict__["__dict__"].__set__
_set_fields_set = BaseModel.__dict__["__pydantic_fields_set__"].__set__
_set_extra = BaseModel.__dict__["__pydantic_extra__"].__set__
_set_private = BaseModel.__dict__["__pydantic_private__"].__set__


class SealedList(list[Any]):
    """The immutable list a sealed message holds for ``string[]`` and message-array fields."""

    __slots__ = ()

    def _refuse(self, *args: object, **kwargs: object) -> NoReturn:
        raise _sealed_error("cannot modify a list field")

    append = extend = insert = remove = pop = clear = sort = reverse = _refuse  # type: ignore[assignment]
    __setitem__ = __delitem__ = __iadd__ = __imul__ = _refuse  # type: ignore[assignment]

    def __deepcopy__(self, memo: dict[int, Any]) -> list[Any]:
        return [copy.deepcopy(item, memo) for item in self]

    def __copy__(self) -> list[Any]:
        return list(self)

    def __reduce__(self) -> tuple[Any, ...]:
        return (list, (list(self),))


class _ArrayRepr:
    """Stands in for an array inside a message repr: small arrays in full, large ones summarized."""

    __slots__ = ("array",)

    def __init__(self, array: np.ndarray[Any, Any]) -> None:
        self.array = array

    def __repr__(self) -> str:
        a = self.array
        body = np.array2string(a, separator=", ", threshold=16, edgeitems=3, max_line_width=10**6)
        size = f", size={a.size}" if a.size > 16 else ""
        return f"array({body}, dtype={a.dtype}{size})"


class _FieldPlan:
    """What sealing and the codec need to know about one class's fields (computed once)."""

    __slots__ = ("all_fields", "nested", "seal")

    def __init__(self, cls: type[Message]) -> None:
        seal: list[tuple[str, int]] = []
        nested: dict[str, type[Message]] = {}
        for name, info in cls.model_fields.items():
            annotation = info.annotation
            if any(isinstance(m, ArrayOf) for m in info.metadata):
                seal.append((name, _ARRAY))
            elif isinstance(annotation, type) and issubclass(annotation, Message):
                seal.append((name, _NESTED))
                nested[name] = annotation
            elif typing.get_origin(annotation) in (list, tuple):
                element = _strip_annotated((typing.get_args(annotation) or (object,))[0])
                if isinstance(element, type) and issubclass(element, Message):
                    seal.append((name, _MESSAGE_LIST))
                    nested[name] = element
                else:
                    seal.append((name, _VALUE_LIST))
        self.seal = tuple(seal)
        self.nested = nested
        self.all_fields = set(cls.model_fields)


def _strip_annotated(tp: Any) -> Any:
    if typing.get_origin(tp) is typing.Annotated:
        return typing.get_args(tp)[0]
    return tp


_PLANS: dict[type[Message], _FieldPlan] = {}
_FACTORIES: dict[type[Message], Callable[[dict[str, Any]], Any]] = {}


def _plan(cls: type[Message]) -> _FieldPlan:
    plan = _PLANS.get(cls)
    if plan is None:
        plan = _PLANS[cls] = _FieldPlan(cls)
    return plan


def _compile_factory(cls: type[Message], plan: _FieldPlan) -> Callable[[dict[str, Any]], Any]:
    """The source of ``cls._sealed_factory()``, compiled: straight-line code for its fields."""
    lines = ["def factory(values):"]
    for name, kind in plan.seal:
        if kind == _ARRAY:
            lines.append(f"    a = values[{name!r}]")
            lines.append("    if a.flags.writeable: a.flags.writeable = False")
        elif kind != _NESTED:
            lines.append(f"    v = values[{name!r}]")
            lines.append(f"    if type(v) is not _SL: values[{name!r}] = _SL(v)")
    # the seal mark is set here, not left to __getattr__ on first use: publishing a decoded
    # message (or a nested one) reads it at once, and the fallback costs far more than the set
    lines += [
        "    msg = _new(_cls)",
        "    _set_dict(msg, values)",
        "    _set_private(msg, _SEAL)",
        "    return msg",
    ]
    ns: dict[str, Any] = {
        "_new": _new,
        "_set_dict": _set_dict,
        "_set_private": _set_private,
        "_SEAL": _SHARED_SEAL,
        "_SL": SealedList,
        "_cls": cls,
    }
    exec(compile("\n".join(lines) + "\n", f"<sealed factory of {cls.__qualname__}>", "exec"), ns)
    factory: Callable[[dict[str, Any]], Any] = ns["factory"]
    return factory


class Message(BaseModel):
    """Base of every ROS message type.

    Subclasses set ``__ros_type__`` (``"std_msgs/msg/String"``), ``__ros_hash__`` (``"RIHS01_..."``)
    and ``__ros_spec__`` (the parsed :class:`~aiorobo.idl.MessageSpec`).
    """

    model_config = ConfigDict(
        extra="forbid",
        validate_assignment=True,
        defer_build=True,
        protected_namespaces=(),
        arbitrary_types_allowed=True,
    )
    __ros_type__: ClassVar[str] = ""
    __ros_hash__: ClassVar[str] = ""
    if TYPE_CHECKING:
        __ros_spec__: ClassVar[MessageSpec]

    # -- the contract with the codec ------------------------------------------------------------

    @classmethod
    def _nested_classes(cls) -> dict[str, type[Message]]:
        """Field name -> nested Message class, for every message-typed field (scalar or array)."""
        return _plan(cls).nested

    @classmethod
    def _construct_trusted(cls, values: dict[str, Any]) -> Self:
        """Build an instance from already valid ``values`` (every field) without validation."""
        msg = cls.__new__(cls)
        _object_setattr(msg, "__dict__", values)
        _object_setattr(msg, "__pydantic_fields_set__", _plan(cls).all_fields)
        _object_setattr(msg, "__pydantic_extra__", None)
        _object_setattr(msg, "__pydantic_private__", None)
        return msg

    @classmethod
    def _construct_sealed(cls, values: dict[str, Any]) -> Self:
        """Build a sealed instance from valid ``values`` (every field) without validation.

        For decoders: nested messages in ``values`` must already be sealed (built this way);
        arrays are made read-only and lists immutable here, in place. Only ``__dict__`` is
        set: the other pydantic slots stay empty and :meth:`__getattr__` supplies them on
        first use (an empty ``__pydantic_private__`` slot means "sealed").
        """
        msg = _new(cls)
        plan = _PLANS.get(cls) or _plan(cls)
        for name, kind in plan.seal:
            value = values[name]
            if kind == _ARRAY:
                if value.flags.writeable:
                    value.flags.writeable = False
            elif kind != _NESTED and type(value) is not SealedList:
                values[name] = SealedList(value)
        _set_dict(msg, values)
        return msg

    @classmethod
    def _sealed_factory(cls) -> Callable[[dict[str, Any]], Self]:
        """``_construct_sealed`` specialized for this class (cached): for decoders.

        The function seals exactly this class's array and list fields (no loop over the plan),
        then allocates the instance and sets its ``__dict__``.
        """
        factory = _FACTORIES.get(cls)
        if factory is None:
            factory = _FACTORIES[cls] = _compile_factory(cls, _plan(cls))
        return factory  # type: ignore[return-value]

    @classmethod
    def _sealed_parts(cls) -> tuple[Any, ...]:
        """What :meth:`_sealed_factory` does, for decoders that inline it (no call per
        message): ``(allocate, set_fields, set_seal, seal_mark, sealed_list, arrays, lists)``.

        ``msg = allocate(cls)``, ``set_fields(msg, values)`` and ``set_seal(msg, seal_mark)``
        build the sealed instance, after the arrays named in ``arrays`` were made read-only and
        the lists named in ``lists`` wrapped in ``sealed_list``.
        """
        plan = _PLANS.get(cls) or _plan(cls)
        arrays = tuple(name for name, kind in plan.seal if kind == _ARRAY)
        lists = tuple(name for name, kind in plan.seal if kind in (_VALUE_LIST, _MESSAGE_LIST))
        return (_new, _set_dict, _set_private, _SHARED_SEAL, SealedList, arrays, lists)

    if not TYPE_CHECKING:  # (so that mypy still reports unknown attributes)

        def __getattr__(self, name: str) -> Any:
            """Fill the pydantic slots a decoded message leaves empty, on first use.

            ``_construct_sealed`` sets only ``__dict__`` (the decoder's hot path): every field
            counts as set, there are no extras, and the message is sealed. Any other name goes
            to pydantic's own ``__getattr__``.
            """
            if name == "__pydantic_private__":
                _set_private(self, _SHARED_SEAL)
                return _SHARED_SEAL
            if name == "__pydantic_fields_set__":
                fields = _plan(type(self)).all_fields
                _set_fields_set(self, fields)
                return fields
            if name == "__pydantic_extra__":
                _set_extra(self, None)
                return None
            return super().__getattr__(name)

    def _seal(self) -> None:
        """Make this message, its nested messages, arrays and lists read-only (idempotent, O(1)
        when already sealed)."""
        private = self.__pydantic_private__
        if type(private) is _SealedPrivate:
            return
        values = self.__dict__
        for name, kind in _plan(type(self)).seal:
            value = values[name]
            if kind == _ARRAY:
                if value.flags.writeable:
                    value = value.view()
                    value.flags.writeable = False
                    values[name] = value
            elif kind == _NESTED:
                value._seal()
            else:
                if kind == _MESSAGE_LIST:
                    for item in value:
                        item._seal()
                if type(value) is not SealedList:
                    values[name] = SealedList(value)
        _object_setattr(self, "__pydantic_private__", _SealedPrivate(private or ()))

    def _is_sealed(self) -> bool:
        """True once :meth:`_seal` ran (the message was published)."""
        return type(self.__pydantic_private__) is _SealedPrivate

    # -- mutation control -----------------------------------------------------------------------

    def __setattr__(self, name: str, value: Any) -> None:
        if type(self.__pydantic_private__) is _SealedPrivate:
            raise _sealed_error(f"cannot set {type(self).__name__}.{name}")
        super().__setattr__(name, value)

    def __delattr__(self, name: str) -> None:
        if type(self.__pydantic_private__) is _SealedPrivate:
            raise _sealed_error(f"cannot delete {type(self).__name__}.{name}")
        super().__delattr__(name)

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = True) -> Self:
        """An unsealed copy; deep by default, so arrays and nested messages are writable copies."""
        return super().model_copy(update=update, deep=deep)

    # -- equality and display -------------------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        if other is self:
            return True
        theirs = other.__dict__
        for name, mine in self.__dict__.items():
            other_value = theirs[name]
            if isinstance(mine, np.ndarray):
                if not (
                    isinstance(other_value, np.ndarray)
                    and mine.shape == other_value.shape
                    and np.array_equal(mine, other_value)
                ):
                    return False
            elif mine != other_value:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]

    def __repr_args__(self) -> Iterable[tuple[str | None, Any]]:
        for name, value in self.__dict__.items():
            yield name, (_ArrayRepr(value) if isinstance(value, np.ndarray) else value)

    def __str__(self) -> str:
        """The same compact form as ``repr`` (``String(data='hi')``), so print() names the type."""
        return self.__repr__()

    def _repr_pretty_(self, printer: Any, cycle: bool) -> None:
        """IPython/Jupyter display: the compact repr."""
        printer.text(f"{type(self).__name__}(...)" if cycle else repr(self))


def sealed_factory(cls: type[Message]) -> Callable[[dict[str, Any]], Any]:
    """The cached constructor of sealed ``cls`` instances from trusted field values.

    It takes a dict holding every field of ``cls`` with values of the right types (nested
    messages already built by their own sealed factory) and returns a sealed message without
    validating them: what the decoders use, offered to hot paths that compute their fields
    from already validated data. The dict becomes the message's storage (do not reuse it).
    Anything built from untrusted input goes through the validating constructor instead.
    """
    return cls._sealed_factory()


class Service:
    """Base of every ROS service type: a namespace holding ``Request``, ``Response``, ``Event``.

    It is not instantiated: build ``AddTwoInts.Request(a=1, b=2)``.
    """

    __ros_type__: ClassVar[str] = ""
    __ros_hash__: ClassVar[str] = ""
    Request: ClassVar[type[Message]]
    Response: ClassVar[type[Message]]
    Event: ClassVar[type[Message]]
    if TYPE_CHECKING:
        __ros_spec__: ClassVar[ServiceSpec]

    def __init__(self, *args: Any, **fields: Any) -> None:
        raise TypeError(
            f"{type(self).__name__} is a service type, not a message: "
            f"build {type(self).__name__}.Request(...) or .Response(...)"
        )


class Action:
    """Base of every ROS action type: ``Goal``, ``Result``, ``Feedback`` and the derived types.

    ``SendGoal`` and ``GetResult`` are :class:`Service` subclasses; ``FeedbackMessage`` is the
    message on the feedback topic.
    """

    __ros_type__: ClassVar[str] = ""
    __ros_hash__: ClassVar[str] = ""
    Goal: ClassVar[type[Message]]
    Result: ClassVar[type[Message]]
    Feedback: ClassVar[type[Message]]
    SendGoal: ClassVar[type[Service]]
    GetResult: ClassVar[type[Service]]
    FeedbackMessage: ClassVar[type[Message]]
    if TYPE_CHECKING:
        __ros_spec__: ClassVar[ActionSpec]

    def __init__(self, *args: Any, **fields: Any) -> None:
        raise TypeError(
            f"{type(self).__name__} is an action type, not a message: "
            f"build {type(self).__name__}.Goal(...)"
        )


def _iter_messages(msg: Message) -> Iterator[Message]:
    """``msg`` and every message nested in it, depth first (for tests and tools)."""
    yield msg
    for name, kind in _plan(type(msg)).seal:
        value = msg.__dict__[name]
        if kind == _NESTED:
            yield from _iter_messages(value)
        elif kind == _MESSAGE_LIST:
            for item in value:
                yield from _iter_messages(item)
