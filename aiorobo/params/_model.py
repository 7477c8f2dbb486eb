"""Pydantic models as groups of parameters: one parameter per field, nested models dotted."""

from __future__ import annotations

import collections.abc
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import pydantic
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from aiorobo._errors import ParameterError
from aiorobo.params._descriptor import FloatingPointRange, IntegerRange
from aiorobo.params._values import INT64_MAX, INT64_MIN, ParameterType

__all__ = ["REQUIRED", "FieldPlan", "ModelBinding", "build_model", "model_reason", "plan_model"]

_SCALARS: dict[object, ParameterType] = {
    bool: ParameterType.BOOL,
    int: ParameterType.INTEGER,
    float: ParameterType.DOUBLE,
    str: ParameterType.STRING,
    bytes: ParameterType.BYTE_ARRAY,
}
_ARRAYS = {
    bool: ParameterType.BOOL_ARRAY,
    int: ParameterType.INTEGER_ARRAY,
    float: ParameterType.DOUBLE_ARRAY,
    str: ParameterType.STRING_ARRAY,
}
_SEQUENCES = {list, tuple, collections.abc.Sequence}

_MISSING = object()
ModelT = TypeVar("ModelT", bound=pydantic.BaseModel)


@dataclass(frozen=True, slots=True)
class FieldPlan:
    """How one model field becomes a parameter."""

    name: str
    path: tuple[str, ...]
    default: object
    """The field's default, or ``REQUIRED`` when it has none."""
    type: ParameterType
    description: str
    additional_constraints: str
    range: IntegerRange | FloatingPointRange | None


REQUIRED = _MISSING


def _strip_optional(annotation: object) -> object:
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        members = [arg for arg in typing.get_args(annotation) if arg is not type(None)]
        if len(members) == 1:
            return members[0]
    return annotation


def _parameter_type(annotation: object, default: object) -> ParameterType | None:
    annotation = _strip_optional(annotation)
    if annotation in _SCALARS:
        return _SCALARS[annotation]
    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        kinds = {_SCALARS.get(type(arg)) for arg in typing.get_args(annotation)}
        return kinds.pop() if len(kinds) == 1 else None
    if origin in _SEQUENCES:
        args = [arg for arg in typing.get_args(annotation) if arg is not Ellipsis]
        if len(set(args)) == 1 and args[0] in _ARRAYS:
            return _ARRAYS[args[0]]
    if default is not _MISSING and default is not None:
        try:
            return ParameterType.of(default)
        except ParameterError:
            return None
    return None


def _constraints(info: FieldInfo, kind: ParameterType) -> tuple[object, str]:
    """``(range or None, constraints text)`` from a field's ``ge/le/gt/lt/multiple_of``."""
    bounds: dict[str, Any] = {}
    for item in info.metadata:
        for key in ("ge", "le", "gt", "lt", "multiple_of"):
            value = getattr(item, key, None)
            if isinstance(value, int | float) and not isinstance(value, bool):
                bounds[key] = value
    symbols = {"ge": ">=", "le": "<=", "gt": ">", "lt": "<", "multiple_of": "multiple of"}
    text = ", ".join(f"{symbols[key]} {value}" for key, value in bounds.items())
    lo, hi = bounds.get("ge"), bounds.get("le")
    if lo is None and hi is None:
        return None, text
    integer_kind = kind in (ParameterType.INTEGER, ParameterType.INTEGER_ARRAY)
    if integer_kind and all(isinstance(v, int) for v in (lo, hi) if v is not None):
        step = bounds.get("multiple_of", 0)
        start = INT64_MIN if lo is None else lo
        on_step = isinstance(step, int) and step > 0 and start % step == 0
        return IntegerRange(start, INT64_MAX if hi is None else hi, step if on_step else 0), text
    if kind in (ParameterType.DOUBLE, ParameterType.DOUBLE_ARRAY):
        start = float("-inf") if lo is None else float(lo)
        return FloatingPointRange(start, float("inf") if hi is None else float(hi)), text
    return None, text


def plan_model(
    model: type[pydantic.BaseModel], prefix: str, values: Mapping[str, object] | None = None
) -> list[FieldPlan]:
    """One :class:`FieldPlan` per leaf field; ``values`` (from an instance) override defaults."""
    plans: list[FieldPlan] = []

    def visit(cls: type[pydantic.BaseModel], path: tuple[str, ...], given: object) -> None:
        for field_name, info in cls.model_fields.items():
            default: object = info.get_default(call_default_factory=True)
            if default is PydanticUndefined:
                default = _MISSING
            if isinstance(given, Mapping) and field_name in given:
                default = given[field_name]
            annotation = _strip_optional(info.annotation)
            if isinstance(annotation, type) and issubclass(annotation, pydantic.BaseModel):
                nested = (
                    default.model_dump() if isinstance(default, pydantic.BaseModel) else default
                )
                visit(annotation, (*path, field_name), nested if nested is not _MISSING else None)
                continue
            kind = _parameter_type(info.annotation, default)
            dotted = ".".join((*path, field_name))
            if kind is None:
                raise ParameterError(
                    f"field {dotted!r} of {model.__name__} ({info.annotation!r}) cannot be a "
                    "parameter: use bool, int, float, str, bytes, a list of those, a Literal "
                    "or a nested model"
                )
            value_range, text = _constraints(info, kind)
            if typing.get_origin(annotation) is typing.Literal:
                options = ", ".join(repr(arg) for arg in typing.get_args(annotation))
                text = ", ".join(filter(None, [text, f"one of {options}"]))
            full = f"{prefix}.{dotted}" if prefix else dotted
            plans.append(
                FieldPlan(
                    name=full,
                    path=(*path, field_name),
                    default=default,
                    type=kind,
                    description=info.description or "",
                    additional_constraints=text,
                    range=value_range,  # type: ignore[arg-type]
                )
            )

    visit(model, (), values)
    return plans


def build_model(
    model: type[ModelT], plans: list[FieldPlan], values: Mapping[str, object]
) -> ModelT:
    """Validate the flat parameter ``values`` (keyed by full name) into a model instance."""
    nested: dict[str, Any] = {}
    for plan in plans:
        if plan.name not in values:
            continue
        target = nested
        for part in plan.path[:-1]:
            target = target.setdefault(part, {})
        target[plan.path[-1]] = values[plan.name]
    return model.model_validate(nested)


def model_reason(model: type[pydantic.BaseModel], error: pydantic.ValidationError) -> str:
    """pydantic's reasons, one ``field: message`` per error."""
    parts = []
    for item in error.errors():
        where = ".".join(str(part) for part in item["loc"]) or "(model)"
        parts.append(f"{where}: {item['msg']}")
    return f"rejected by {model.__name__}: " + "; ".join(parts)


class ModelBinding(Generic[ModelT]):
    """A model declared in a store: its field plans, and validation of changes through it."""

    def __init__(self, model: type[ModelT] | ModelT, prefix: str) -> None:
        instance = isinstance(model, pydantic.BaseModel)
        self.model: type[ModelT] = type(model) if instance else model  # type: ignore[assignment]
        self.prefix = prefix
        given = model.model_dump() if isinstance(model, pydantic.BaseModel) else None
        self.plans = plan_model(self.model, prefix, given)
        self.names = frozenset(plan.name for plan in self.plans)

    def build(self, values: Mapping[str, object]) -> ModelT:
        """The model from flat values; ParameterError with pydantic's reason if it rejects."""
        try:
            return build_model(self.model, self.plans, values)
        except pydantic.ValidationError as error:
            reason = model_reason(self.model, error)
            raise ParameterError(f"cannot declare {self.model.__name__}: {reason}") from None

    def check(self, pairs: list[tuple[str, object]], current: Mapping[str, object]) -> str | None:
        """Why the model rejects these changes to its ``current`` values, or None."""
        relevant = [(name, value) for name, value in pairs if name in self.names]
        if not relevant:
            return None
        candidate = {name: current[name] for name in self.names}
        candidate.update(relevant)
        try:
            build_model(self.model, self.plans, candidate)
        except pydantic.ValidationError as error:
            return model_reason(self.model, error)
        return None
