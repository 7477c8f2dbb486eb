"""The parameter store behind ``node.declare_parameter``: declare, validate, set, observe."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, TypeVar, overload

from aiorobo._errors import ParameterError
from aiorobo.params._descriptor import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetResult,
    coerce_range,
    range_violation,
)
from aiorobo.params._events import DEFAULT_BUFFER, EventHub, ParameterEvent, ParameterEventStream
from aiorobo.params._values import (
    ParameterType,
    StoredValue,
    normalize_value,
    public_value,
    validate_parameter_name,
)

if TYPE_CHECKING:
    import pydantic

    from aiorobo.params._model import ModelBinding

__all__ = ["ParameterList", "ParameterStore", "Validator"]

Validator = Callable[[list[tuple[str, object]]], "str | None"]
"""``fn([(name, new_value), ...])`` returns a reason to reject the change, or None to accept."""

ModelT = TypeVar("ModelT", bound="pydantic.BaseModel")
_SEPARATOR = "."


@dataclass(frozen=True, slots=True)
class ParameterList:
    """``rcl_interfaces/msg/ListParametersResult``: matching names and their prefixes."""

    names: tuple[str, ...]
    prefixes: tuple[str, ...]


@dataclass(slots=True)
class _Entry:
    descriptor: ParameterDescriptor
    value: StoredValue


@dataclass(slots=True)
class _Change:
    name: str
    entry: _Entry | None  # None: the parameter is deleted
    kind: Literal["new", "changed", "deleted"]


class ParameterStore:
    """A node's parameters, ROS 2 style.

    ``overrides`` (from ``-p`` arguments and parameter files) win over declared defaults.
    Setting checks read-only flags, types (unless ``dynamic_typing``), ranges, then the
    validators; every accepted change is published as a :class:`ParameterEvent` to the
    :meth:`changes` iterators and :meth:`subscribe` callbacks. Not thread-safe: use it from
    the event loop's thread.
    """

    def __init__(
        self,
        node_fqn: str,
        overrides: Mapping[str, object] | None = None,
        *,
        allow_undeclared: bool = False,
    ) -> None:
        self.node_fqn = node_fqn
        self.allow_undeclared = allow_undeclared
        self._overrides = dict(overrides or {})
        self._entries: dict[str, _Entry] = {}
        self._validators: list[Validator] = []
        self._model_checks: list[Validator] = []
        self._models: dict[tuple[type[pydantic.BaseModel], str], ModelBinding[Any]] = {}
        self._owner: dict[str, str] = {}
        self._hub = EventHub()

    # -- declaring -------------------------------------------------------------------------

    @property
    def overrides(self) -> Mapping[str, object]:
        """The override values this store was given (read-only view)."""
        return dict(self._overrides)

    def add_override(self, name: str, value: object) -> None:
        """An override for a parameter not declared yet: it wins over the default when the
        parameter is declared."""
        self._overrides[name] = value

    def declare(
        self,
        name: str,
        default: object = None,
        *,
        description: str = "",
        read_only: bool = False,
        range: IntegerRange | FloatingPointRange | tuple[float, float] | None = None,
        type: ParameterType | None = None,
        dynamic_typing: bool = False,
        additional_constraints: str = "",
        ignore_override: bool = False,
    ) -> object:
        """Declare a parameter and return its value (the override if any, else ``default``).

        The type comes from ``type``, else the default, else the override; a parameter with
        none of these needs ``dynamic_typing=True``. Raises ParameterError when the name is
        taken or invalid, or the value breaks the type, range or a validator.
        """
        entry = self._make_entry(
            name,
            default,
            ParameterDescriptor(
                name=validate_parameter_name(name),
                type=ParameterType.NOT_SET,
                description=description,
                additional_constraints=additional_constraints,
                read_only=read_only,
                dynamic_typing=dynamic_typing,
            ),
            range,
            type,
            ignore_override,
        )
        self._declare_entries({name: entry})
        return public_value(entry.value)

    def _make_entry(
        self,
        name: str,
        default: object,
        base: ParameterDescriptor,
        value_range: object,
        declared: ParameterType | None,
        ignore_override: bool,
    ) -> _Entry:
        if name in self._entries:
            raise ParameterError(f"parameter {name!r} is already declared")
        overridden = not ignore_override and name in self._overrides
        value = self._overrides[name] if overridden else default
        source = "the override" if overridden else "the default"
        try:
            if declared is None and default is not None:
                declared = normalize_value(default)[0]
            if declared is None and value is not None:
                declared = normalize_value(value)[0]
            if declared is None and not base.dynamic_typing:
                raise ParameterError(
                    "it has no default, type or override: give a default, "
                    "type=ParameterType.<X> or dynamic_typing=True"
                )
            declared = ParameterType(declared or ParameterType.NOT_SET)
            kind, stored = normalize_value(value, declared)
        except ParameterError as error:
            raise ParameterError(f"cannot declare parameter {name!r}: {error}") from None
        if not base.dynamic_typing and kind not in (declared, ParameterType.NOT_SET):
            raise ParameterError(
                f"cannot declare parameter {name!r}: {source} {value!r} is {kind.name}, "
                f"but the parameter is {declared.name}"
            )
        final_type = kind if base.dynamic_typing and kind is not ParameterType.NOT_SET else declared
        int_range, float_range = coerce_range(name, value_range, final_type)
        descriptor = dataclasses.replace(
            base, type=final_type, integer_range=int_range, floating_point_range=float_range
        )
        reason = range_violation(descriptor, stored)
        if reason:
            raise ParameterError(f"cannot declare parameter {name!r} with {source}: {reason}")
        return _Entry(descriptor, stored)

    def _declare_entries(self, entries: Mapping[str, _Entry]) -> None:
        pairs = [(name, public_value(entry.value)) for name, entry in entries.items()]
        reason = self._check(pairs)
        if reason:
            raise ParameterError(f"cannot declare {', '.join(entries)}: {reason}")
        self._entries.update(entries)
        self._publish([_Change(name, entry, "new") for name, entry in entries.items()])

    def declare_model(self, model: type[ModelT] | ModelT, *, prefix: str = "") -> ModelT:
        """Declare one parameter per field of a pydantic model and return the model built
        from the effective values.

        Nested models become dotted names (``prefix.motor.kp``); ``Field(description=...)``
        fills the descriptor and ``ge``/``le`` become its range. Later changes to these
        parameters must also pass the model's validation (rejected with pydantic's reason).
        """
        from aiorobo.params._model import REQUIRED, ModelBinding

        prefix = validate_parameter_name(prefix.rstrip(_SEPARATOR)) if prefix else ""
        binding = ModelBinding(model, prefix)
        entries: dict[str, _Entry] = {}
        for plan in binding.plans:
            if plan.default is REQUIRED and plan.name not in self._overrides:
                raise ParameterError(
                    f"{binding.model.__name__}.{'.'.join(plan.path)} has no default: give it "
                    f"one or an override for parameter {plan.name!r}"
                )
            base = ParameterDescriptor(
                name=validate_parameter_name(plan.name),
                type=plan.type,
                description=plan.description,
                additional_constraints=plan.additional_constraints,
            )
            default = None if plan.default is REQUIRED else plan.default
            entries[plan.name] = self._make_entry(
                plan.name, default, base, plan.range, plan.type, False
            )
        instance = binding.build({name: public_value(e.value) for name, e in entries.items()})
        self._declare_entries(entries)
        self._model_checks.append(lambda pairs: binding.check(pairs, self._current(binding)))
        self._models[(binding.model, prefix)] = binding
        self._owner.update(dict.fromkeys(binding.names, binding.model.__name__))
        return instance

    def _current(self, binding: ModelBinding[Any]) -> dict[str, object]:
        return {name: public_value(self._entries[name].value) for name in binding.names}

    def get_model(self, model: type[ModelT], *, prefix: str = "") -> ModelT:
        """The model rebuilt from the current values of parameters it declared."""
        binding = self._models.get((model, prefix.rstrip(_SEPARATOR)))
        if binding is None:
            raise ParameterError(f"{model.__name__} (prefix {prefix!r}) was not declared")
        instance: ModelT = binding.build(self._current(binding))
        return instance

    def declare_overrides(self) -> list[str]:
        """Declare every override not declared yet (rclpy's
        ``automatically_declare_parameters_from_overrides``); returns their names."""
        names = [name for name in self._overrides if name not in self._entries]
        for name in names:
            self.declare(name)
        return names

    def undeclare(self, name: str) -> None:
        """Remove a parameter (not a read-only one, nor one a model declared)."""
        entry = self._require(name)
        if entry.descriptor.read_only:
            raise ParameterError(f"cannot undeclare read-only parameter {name!r}")
        if name in self._owner:
            raise ParameterError(
                f"cannot undeclare {name!r}: it belongs to model {self._owner[name]}"
            )
        del self._entries[name]
        self._publish([_Change(name, None, "deleted")])

    # -- reading ---------------------------------------------------------------------------

    def _require(self, name: str) -> _Entry:
        entry = self._entries.get(name)
        if entry is None:
            raise ParameterError(f"parameter {name!r} is not declared on {self.node_fqn}")
        return entry

    def get(self, name: str) -> object:
        """The value; ParameterError if undeclared or declared with a type but no value."""
        entry = self._require(name)
        descriptor = entry.descriptor
        if entry.value is None and not descriptor.dynamic_typing:
            raise ParameterError(
                f"parameter {name!r} ({descriptor.type.name}) has no value: give it a "
                "default, an override or set it first"
            )
        return public_value(entry.value)

    def get_or(self, name: str, default: object = None) -> object:
        """The value, or ``default`` when the parameter is undeclared or has no value."""
        entry = self._entries.get(name)
        if entry is None or entry.value is None:
            return default
        return public_value(entry.value)

    def has(self, name: str) -> bool:
        """Whether ``name`` is declared."""
        return name in self._entries

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __len__(self) -> int:
        return len(self._entries)

    def as_dict(self) -> dict[str, object]:
        """Every parameter's value, by name (sorted)."""
        return {name: public_value(self._entries[name].value) for name in sorted(self._entries)}

    def describe(self, name: str) -> ParameterDescriptor:
        """The descriptor of a declared parameter."""
        return self._require(name).descriptor

    def type_of(self, name: str) -> ParameterType:
        """The current value's type; NOT_SET for undeclared names (as GetParameterTypes)."""
        entry = self._entries.get(name)
        if entry is None or entry.value is None:
            return ParameterType.NOT_SET
        return entry.descriptor.type

    def list_parameters(self, prefixes: Sequence[str] = (), depth: int = 0) -> ParameterList:
        """Names matching ``prefixes`` up to ``depth`` dot-levels below them (0: any depth),
        with the prefixes of the names found: ``rcl_interfaces/srv/ListParameters``."""
        prefixes = (prefixes,) if isinstance(prefixes, str) else tuple(prefixes)

        def shallow(rest: str) -> bool:
            return depth == 0 or rest.count(_SEPARATOR) < depth

        names: list[str] = []
        found: list[str] = []
        for name in sorted(self._entries):
            if prefixes:
                if not any(
                    name == prefix
                    or (name.startswith(prefix + _SEPARATOR) and shallow(name[len(prefix) + 1 :]))
                    for prefix in prefixes
                ):
                    continue
            elif not shallow(name):
                continue
            names.append(name)
            if _SEPARATOR in name:
                parent = name.rsplit(_SEPARATOR, 1)[0]
                if parent not in found:
                    found.append(parent)
        return ParameterList(tuple(names), tuple(found))

    def names(self, prefixes: Sequence[str] = (), depth: int = 0) -> list[str]:
        """The names :meth:`list_parameters` finds, sorted."""
        return list(self.list_parameters(prefixes, depth).names)

    # -- setting ---------------------------------------------------------------------------

    def add_validator(self, validator: Validator) -> Callable[[], None]:
        """Check every change before it is applied (like rclpy's on_set_parameters
        callbacks, also run at declaration); returns a function that removes it."""
        self._validators.append(validator)
        return lambda: self.remove_validator(validator)

    def remove_validator(self, validator: Validator) -> None:
        """Stop calling ``validator`` (no error if it is not registered)."""
        if validator in self._validators:
            self._validators.remove(validator)

    def _check(self, pairs: list[tuple[str, object]]) -> str | None:
        for validator in (*self._model_checks, *self._validators):
            try:
                reason = validator(pairs)
            except Exception as error:
                name = getattr(validator, "__qualname__", repr(validator))
                return f"validator {name} raised {type(error).__name__}: {error}"
            if reason:
                return str(reason)
        return None

    def _prepare(self, name: str, value: object) -> _Change | str:
        entry = self._entries.get(name)
        if entry is None:
            if not self.allow_undeclared or value is None:
                return f"parameter {name!r} is not declared on {self.node_fqn}"
            try:
                base = ParameterDescriptor(validate_parameter_name(name), ParameterType.NOT_SET)
                kind, stored = normalize_value(value)
            except ParameterError as error:
                return str(error)
            descriptor = dataclasses.replace(base, type=kind, dynamic_typing=True)
            return _Change(name, _Entry(descriptor, stored), "new")
        descriptor = entry.descriptor
        if descriptor.read_only:
            return f"parameter {name!r} is read-only"
        if value is None and descriptor.dynamic_typing:
            return _Change(name, None, "deleted")
        expected = descriptor.type
        try:
            kind, stored = normalize_value(value, expected)
        except ParameterError as error:
            return f"parameter {name!r}: {error}"
        if kind is not expected:
            if not descriptor.dynamic_typing:
                return (
                    f"parameter {name!r} is {expected.name}; cannot set a {kind.name} value "
                    "(declare it with dynamic_typing=True to allow type changes)"
                )
            descriptor = dataclasses.replace(
                descriptor, type=kind, integer_range=None, floating_point_range=None
            )
        reason = range_violation(descriptor, stored)
        if reason:
            return reason
        return _Change(name, _Entry(descriptor, stored), "changed")

    def _apply(self, changes: list[_Change]) -> SetResult:
        pairs = [
            (c.name, None if c.entry is None else public_value(c.entry.value)) for c in changes
        ]
        reason = self._check(pairs)
        if reason:
            return SetResult(False, reason)
        for change in changes:
            if change.entry is None:
                self._entries.pop(change.name, None)
            else:
                self._entries[change.name] = change.entry
        self._publish(changes)
        return SetResult(True)

    def set(self, name: str, value: object) -> SetResult:
        """Set one parameter; the result says whether it was accepted and why not.

        ``None`` deletes a dynamically typed parameter, as NOT_SET does in ROS 2.
        """
        change = self._prepare(name, value)
        if isinstance(change, str):
            return SetResult(False, change)
        return self._apply([change])

    @overload
    def set_many(
        self, values: Mapping[str, object], *, atomic: Literal[False] = False
    ) -> list[SetResult]: ...
    @overload
    def set_many(self, values: Mapping[str, object], *, atomic: Literal[True]) -> SetResult: ...
    def set_many(
        self, values: Mapping[str, object], *, atomic: bool = False
    ) -> list[SetResult] | SetResult:
        """Set several parameters: one by one (one result and event each) or, with
        ``atomic=True``, all or none (one result, one event)."""
        if not atomic:
            return [self.set(name, value) for name, value in values.items()]
        changes: list[_Change] = []
        for name, value in values.items():
            change = self._prepare(name, value)
            if isinstance(change, str):
                return SetResult(False, change)
            changes.append(change)
        return self._apply(changes)

    # -- observing -------------------------------------------------------------------------

    def changes(self, *, buffer: int = DEFAULT_BUFFER) -> ParameterEventStream:
        """An async iterator of every :class:`ParameterEvent` from now on, with its own
        bounded buffer (the oldest events are dropped and counted when it falls behind)."""
        return self._hub.stream(buffer)

    def subscribe(self, callback: Callable[[ParameterEvent], object]) -> Callable[[], None]:
        """Call ``callback(event)`` synchronously on each change; returns the unsubscriber."""
        return self._hub.subscribe(callback)

    def _publish(self, changes: Iterable[_Change]) -> None:
        new: list[tuple[str, object]] = []
        changed: list[tuple[str, object]] = []
        deleted: list[str] = []
        for change in changes:
            if change.entry is None:
                deleted.append(change.name)
            else:
                target = new if change.kind == "new" else changed
                target.append((change.name, public_value(change.entry.value)))
        self._hub.publish(ParameterEvent(tuple(new), tuple(changed), tuple(deleted), self.node_fqn))
