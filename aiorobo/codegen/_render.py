"""Python source of Message/Service/Action classes from parsed specs (the codegen's renderer).

One *module* is rendered per top-level interface (a .msg, .srv or .action file): the message
class, or the service/action class with all its derived message classes. Types from other
modules are referenced by a local name; the caller decides how that name gets bound (an import
statement in generated files, a namespace entry in :func:`aiorobo.codegen.build_classes`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from aiorobo.idl._spec import (
    ActionSpec,
    ArrayKind,
    Constant,
    Field,
    FieldType,
    MessageSpec,
    ServiceSpec,
)

__all__ = ["RenderedModule", "module_name_of", "render_module", "snake_case"]

Spec = MessageSpec | ServiceSpec | ActionSpec

#: The one runtime module generated code imports (see its docstring).
RUNTIME_MODULE = "aiorobo.codegen.runtime"

#: Mixin classes of :data:`RUNTIME_MODULE` giving builtin types their helpers: canonical name
#: -> class name.
MIXINS: dict[str, str] = {
    "builtin_interfaces/msg/Time": "TimeMixin",
    "builtin_interfaces/msg/Duration": "DurationMixin",
}

_SCALAR_ALIAS = {
    "bool": "Bool",
    "byte": "Byte",
    "char": "Char",
    "int8": "Int8",
    "uint8": "UInt8",
    "int16": "Int16",
    "uint16": "UInt16",
    "int32": "Int32",
    "uint32": "UInt32",
    "int64": "Int64",
    "uint64": "UInt64",
    "float32": "Float32",
    "float64": "Float64",
    "string": "Str",
    "wstring": "Str",
}
_PY_TYPE = {"bool": "bool", "byte": "bytes", "string": "str", "wstring": "str"}
_ZERO = {"bool": "False", "byte": 'b"\\x00"', "string": '""', "wstring": '""'}
_NUMPY_TYPE = {
    "bool": "bool_",
    "byte": "uint8",
    "char": "uint8",
}
_DERIVED_SUFFIXES = (
    "_SendGoal_Request",
    "_SendGoal_Response",
    "_SendGoal_Event",
    "_GetResult_Request",
    "_GetResult_Response",
    "_GetResult_Event",
    "_FeedbackMessage",
    "_SendGoal",
    "_GetResult",
    "_Request",
    "_Response",
    "_Event",
    "_Goal",
    "_Result",
    "_Feedback",
)


def snake_case(name: str) -> str:
    """rosidl's module name of a type: ``PoseStamped`` -> ``pose_stamped``, ``TF2Error`` ->
    ``tf2_error``."""
    s = re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", name)
    s = re.sub(r"(?<=[A-Z])([A-Z][a-z])", r"_\1", s)
    return s.lower()


def module_name_of(canonical: str, prefix: str = "interfaces.") -> str:
    """The module defining ``canonical`` (``pkg/msg/Name``, derived names included)."""
    package, kind, name = canonical.split("/")
    if kind != "msg":
        for suffix in _DERIVED_SUFFIXES:
            if name.endswith(suffix):
                name = name[: -len(suffix)]
                break
    return f"{prefix}{package}.{kind}._{snake_case(name)}"


def _is_numpy_array(t: FieldType) -> bool:
    return t.is_array and t.is_primitive and t.base not in ("string", "wstring")


def _float_literal(value: float) -> str:
    if math.isnan(value):
        return 'float("nan")'
    if math.isinf(value):
        return 'float("inf")' if value > 0 else 'float("-inf")'
    return repr(float(value))


def _literal(value: object, base: str) -> str:
    if base in ("float32", "float64"):
        return _float_literal(float(value))  # type: ignore[arg-type]
    if isinstance(value, str):
        return _string_literal(value)
    return repr(value)


def _string_literal(text: str) -> str:
    """A double-quoted literal (deterministic, ruff-style)."""
    body = repr(text)
    if body.startswith("'") and '"' not in text:
        body = '"' + body[1:-1].replace("\\'", "'") + '"'
    return body


def _text_block(text: str, indent: str) -> str:
    lines = text.splitlines(keepends=True) or [""]
    inner = "".join(f"{indent}    {_string_literal(line)}\n" for line in lines)
    return f"(\n{inner}{indent})"


@dataclass
class RenderedModule:
    """The source of one generated module and the external names it needs bound."""

    source: str
    #: local name -> canonical name of a type defined in another module.
    external: dict[str, str] = field(default_factory=dict)
    #: class names the module defines (exported from the package's ``__init__``).
    exports: list[str] = field(default_factory=list)


class _Renderer:
    def __init__(self, local: dict[str, str]) -> None:
        self.local = local  # canonical name -> class name, for types of this module
        self.external: dict[str, str] = {}
        self.uses_numpy = False
        self.uses_sequence = False
        self.aliases: set[str] = set()
        self.helpers: set[str] = set()
        self.used: set[str] = set()

    def class_ref(self, canonical: str) -> str:
        if canonical in self.local:
            return self.local[canonical]
        short = canonical.rsplit("/", 1)[-1]
        taken = {v for k, v in self.external.items() if v != canonical} | set(self.local.values())
        name = short if short not in taken else canonical.replace("/", "_")
        self.external[name] = canonical
        return name

    # -- one field --------------------------------------------------------------------------------

    def annotation(self, t: FieldType) -> str:
        if _is_numpy_array(t):
            self.uses_numpy = True
            self.helpers.add("array_of")
            self.used.update(("Annotated", "NDArray"))
            size = ""
            if t.array is ArrayKind.FIXED:
                size = f", fixed={t.array_size}"
            elif t.array is ArrayKind.BOUNDED:
                size = f", bound={t.array_size}"
            numpy_type = self.numpy_type(t.base)
            array_of = _S("array_of")
            return f'{_S("Annotated")}[{_S("NDArray")}[{numpy_type}], {array_of}("{t.base}"{size})]'
        element = self.element_annotation(t)
        return f"list[{element}]" if t.is_array else element

    def element_annotation(self, t: FieldType) -> str:
        if not t.is_primitive:
            return self.class_ref(t.base)
        if t.string_bound is not None:
            helper = "bounded_wstr" if t.base == "wstring" else "bounded_str"
            self.helpers.add(helper)
            self.used.add("Annotated")
            return f"{_S('Annotated')}[str, {_S(helper)}({t.string_bound})]"
        alias = _SCALAR_ALIAS[t.base]
        self.aliases.add(alias)
        return _S(alias)

    @staticmethod
    def numpy_type(base: str) -> str:
        return f"{_S('np')}.{_NUMPY_TYPE.get(base, base)}"

    def default(self, f: Field) -> str:
        t = f.type
        if _is_numpy_array(t):
            self.helpers.add("array_default")
            if f.default is not None:
                values = _value_repr(f.default, t.base)
                factory = f'{_S("array_default")}("{t.base}", {values})'
            elif t.array is ArrayKind.FIXED:
                factory = f'{_S("array_default")}("{t.base}", fixed={t.array_size})'
            else:
                factory = f'{_S("array_default")}("{t.base}")'
            return f"{_S('pydantic')}.Field(default_factory={factory})"
        if t.is_array:
            sizes = ""
            if t.array is ArrayKind.FIXED:
                sizes = f", min_length={t.array_size}, max_length={t.array_size}"
            elif t.array is ArrayKind.BOUNDED:
                sizes = f", max_length={t.array_size}"
            if f.default is not None:
                items = ", ".join(_literal(v, t.base) for v in f.default)  # type: ignore[attr-defined]
                factory = f"[{items}].copy"
            elif t.array is ArrayKind.FIXED:
                item = _ZERO[t.base] if t.is_primitive else f"{self.class_ref(t.base)}()"
                factory = f"lambda: [{item} for _ in range({t.array_size})]"
            else:
                factory = "list"
            return f"{_S('pydantic')}.Field(default_factory={factory}{sizes})"
        if not t.is_primitive:
            return f"{_S('pydantic')}.Field(default_factory={self.class_ref(t.base)})"
        if f.default is not None:
            return _literal(f.default, t.base)
        if t.base in _ZERO:
            return _ZERO[t.base]
        return "0.0" if t.base.startswith("float") else "0"

    def init_type(self, t: FieldType) -> str:
        if _is_numpy_array(t):
            self.uses_sequence = True
            scalar = self.scalar_init_type(t.base)
            extra = " | bytes" if t.base in ("byte", "char", "uint8", "int8") else ""
            numpy_type = self.numpy_type(t.base)
            return f"{_S('Sequence')}[{scalar}] | {_S('NDArray')}[{numpy_type}]{extra}"
        element = self.class_ref(t.base) if not t.is_primitive else self.scalar_init_type(t.base)
        if t.is_array:
            self.uses_sequence = True
            return f"{_S('Sequence')}[{element}]"
        return element

    @staticmethod
    def scalar_init_type(base: str) -> str:
        if base == "byte":
            return "bytes | int"
        if base in _PY_TYPE:
            return _PY_TYPE[base]
        return "float" if base.startswith("float") else "int"

    # -- one class --------------------------------------------------------------------------------

    def message_class(self, spec: MessageSpec, class_name: str, type_hash: str) -> str:
        bases = _S("Message")
        if spec.name in MIXINS:
            bases = f"{_S(MIXINS[spec.name])}, {bases}"
        out = [f"class {class_name}({bases}):"]
        out.append(f'    """The ROS 2 message type ``{spec.name}`` (generated)."""')
        out.append("")
        cv = _S("ClassVar")
        out.append(f'    __ros_type__: {cv}[str] = "{spec.name}"')
        out.append(f'    __ros_hash__: {cv}[str] = "{type_hash}"')
        out.append(f"    __ros_spec__: {cv}[_s.MessageSpec] = {self.spec_expr(spec, '    ')}")
        if spec.constants:
            out.append("")
            for c in spec.constants:
                py = self.scalar_init_type(c.type).split(" | ")[0]
                out.append(f"    {c.name}: {cv}[{py}] = {_literal(c.value, c.type)}")
        if spec.fields:
            out.append("")
            for f in spec.fields:
                out.append(f"    {f.name}: {self.annotation(f.type)} = {self.default(f)}")
            out.append("")
            out.append(f"    if {_S('TYPE_CHECKING')}:")
            out.append("")
            out.append("        def __init__(")
            out.append("            self,")
            out.append("            *,")
            for f in spec.fields:
                out.append(f"            {f.name}: {self.init_type(f.type)} = ...,")
            out.append("        ) -> None: ...")
        return "\n".join(out) + "\n"

    def spec_expr(self, spec: MessageSpec, indent: str) -> str:
        inner = indent + "    "
        parts = [f"{inner}{_string_literal(spec.name)},"]
        if spec.fields:
            fields = "".join(f"{inner}    {self.field_expr(f)},\n" for f in spec.fields)
            parts.append(f"{inner}fields=(\n{fields}{inner}),")
        if spec.constants:
            consts = "".join(f"{inner}    {self.constant_expr(c)},\n" for c in spec.constants)
            parts.append(f"{inner}constants=(\n{consts}{inner}),")
        parts.append(f"{inner}source={_text_block(spec.source, inner)},")
        return "_s.MessageSpec(\n" + "\n".join(parts) + f"\n{indent})"

    @staticmethod
    def field_type_expr(t: FieldType) -> str:
        args = [_string_literal(t.base)]
        if t.array is not ArrayKind.SCALAR:
            args.append(f"_s.ArrayKind.{t.array.name}")
        if t.array_size is not None:
            args.append(f"array_size={t.array_size}")
        if t.string_bound is not None:
            args.append(f"string_bound={t.string_bound}")
        return f"_s.FieldType({', '.join(args)})"

    def field_expr(self, f: Field) -> str:
        args = [_string_literal(f.name), self.field_type_expr(f.type)]
        if f.default is not None:
            args.append(f"default={_value_repr(f.default, f.type.base)}")
            args.append(f"default_text={_string_literal(f.default_text)}")
        return f"_s.Field({', '.join(args)})"

    @staticmethod
    def constant_expr(c: Constant) -> str:
        value = _value_repr(c.value, c.type)
        text = _string_literal(c.value_text)
        return f"_s.Constant({_string_literal(c.name)}, {_string_literal(c.type)}, {value}, {text})"


def _value_repr(value: object, base: str) -> str:
    """A literal of a default or constant: a tuple for arrays (``()`` when empty)."""
    if isinstance(value, tuple):
        inner = ", ".join(_literal(v, base) for v in value)
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    return _literal(value, base)


def _service_class(
    name: str, spec: ServiceSpec, classes: tuple[str, str, str], type_hash: str
) -> str:
    request, response, event = classes
    cv = _S("ClassVar")
    alias = _S("TypeAlias")  # type checkers see AddTwoInts.Request as the class itself
    return (
        f"class {name}({_S('Service')}):\n"
        f'    """The ROS 2 service type ``{spec.name}`` (generated)."""\n\n'
        f'    __ros_type__: {cv}[str] = "{spec.name}"\n'
        f'    __ros_hash__: {cv}[str] = "{type_hash}"\n'
        f"    __ros_spec__: {cv}[_s.ServiceSpec] = _s.ServiceSpec(\n"
        f'        "{spec.name}",\n'
        f"        {request}.__ros_spec__,\n"
        f"        {response}.__ros_spec__,\n"
        f"        {event}.__ros_spec__,\n"
        f"        source={_text_block(spec.source, '        ')},\n"
        f"    )\n\n"
        f"    Request: {alias} = {request}\n"
        f"    Response: {alias} = {response}\n"
        f"    Event: {alias} = {event}\n"
    )


def _action_class(name: str, spec: ActionSpec, type_hash: str) -> str:
    n = name
    cv = _S("ClassVar")
    alias = _S("TypeAlias")
    return (
        f"class {n}({_S('Action')}):\n"
        f'    """The ROS 2 action type ``{spec.name}`` (generated)."""\n\n'
        f'    __ros_type__: {cv}[str] = "{spec.name}"\n'
        f'    __ros_hash__: {cv}[str] = "{type_hash}"\n'
        f"    __ros_spec__: {cv}[_s.ActionSpec] = _s.ActionSpec(\n"
        f'        "{spec.name}",\n'
        f"        {n}_Goal.__ros_spec__,\n"
        f"        {n}_Result.__ros_spec__,\n"
        f"        {n}_Feedback.__ros_spec__,\n"
        f"        {n}_SendGoal.__ros_spec__,\n"
        f"        {n}_GetResult.__ros_spec__,\n"
        f"        {n}_FeedbackMessage.__ros_spec__,\n"
        f"        source={_text_block(spec.source, '        ')},\n"
        f"    )\n\n"
        f"    Goal: {alias} = {n}_Goal\n"
        f"    Result: {alias} = {n}_Result\n"
        f"    Feedback: {alias} = {n}_Feedback\n"
        f"    SendGoal: {alias} = {n}_SendGoal\n"
        f"    GetResult: {alias} = {n}_GetResult\n"
        f"    FeedbackMessage: {alias} = {n}_FeedbackMessage\n"
    )


def _messages_of(spec: Spec) -> list[MessageSpec]:
    if isinstance(spec, MessageSpec):
        return [spec]
    return list(spec.messages())


def render_module(
    spec: Spec,
    type_hash: Callable[[str], str],
    import_prefix: Callable[[str], str] | None = None,
) -> RenderedModule:
    """Render the classes of one interface file; ``type_hash(name)`` gives each RIHS01 hash.

    With ``import_prefix`` (canonical name -> package prefix such as ``"interfaces."``), types
    of other modules are imported; without it the caller binds them in the module namespace.
    """
    messages = _messages_of(spec)
    local = {m.name: m.short_name for m in messages}
    local[spec.name] = spec.short_name
    if isinstance(spec, ActionSpec):
        local[spec.send_goal.name] = spec.send_goal.short_name
        local[spec.get_result.name] = spec.get_result.short_name
    r = _Renderer(local)
    blocks: list[str] = []

    def emit_service(service: ServiceSpec) -> None:
        names = tuple(local[m.name] for m in service.messages())
        for message in service.messages():
            blocks.append(r.message_class(message, local[message.name], type_hash(message.name)))
        blocks.append(
            _service_class(
                local[service.name],
                service,
                (names[0], names[1], names[2]),
                type_hash(service.name),
            )
        )

    if isinstance(spec, MessageSpec):
        blocks.append(r.message_class(spec, local[spec.name], type_hash(spec.name)))
    elif isinstance(spec, ServiceSpec):
        emit_service(spec)
    else:
        for message in (spec.goal, spec.result, spec.feedback):
            blocks.append(r.message_class(message, local[message.name], type_hash(message.name)))
        emit_service(spec.send_goal)
        emit_service(spec.get_result)
        fm = spec.feedback_message
        blocks.append(r.message_class(fm, local[fm.name], type_hash(fm.name)))
        blocks.append(_action_class(spec.short_name, spec, type_hash(spec.name)))
    header = _header(spec, r, import_prefix)
    taken = set(r.local.values()) | set(r.external)
    for message in messages:
        taken.update(f.name for f in message.fields)
        taken.update(c.name for c in message.constants)
    exports = sorted(set(local.values()))
    source = _resolve_symbols(header + "\n\n\n" + "\n\n".join(blocks), taken)
    return RenderedModule(source, dict(r.external), exports)


def _header(spec: Spec, r: _Renderer, import_prefix: Callable[[str], str] | None) -> str:
    kind = {MessageSpec: "message", ServiceSpec: "service", ActionSpec: "action"}[type(spec)]
    lines = [f'"""The ROS 2 {kind} ``{spec.name}`` and its Python classes."""', ""]
    typing_names = ["TYPE_CHECKING"]
    if "Annotated" in r.used:
        typing_names.append("Annotated")
    typing_names.append("ClassVar")
    if isinstance(spec, ServiceSpec | ActionSpec):
        typing_names.append("TypeAlias")
    lines.append(f"from typing import {', '.join(_imported(n) for n in typing_names)}")
    lines.append("")
    if r.uses_numpy:
        lines.append(f"import numpy{_as('np')}")
    lines.append(f"import pydantic{_as('pydantic')}")
    if r.uses_numpy:
        lines.append(f"from numpy.typing import {_imported('NDArray')}")
    lines.append("")
    bases = ["Message"]
    if isinstance(spec, ServiceSpec | ActionSpec):
        bases.append("Service")
    if isinstance(spec, ActionSpec):
        bases.insert(0, "Action")
    mixins = sorted({MIXINS[m.name] for m in _messages_of(spec) if m.name in MIXINS})
    runtime_names = [*bases, *sorted(r.aliases | r.helpers), *mixins]
    package, _, module = RUNTIME_MODULE.rpartition(".")
    lines.append(f"from {package} import {module} as _s")
    listed = ", ".join(_imported(n) for n in runtime_names)
    if len(runtime_names) <= 3:
        lines.append(f"from {RUNTIME_MODULE} import {listed}")
    else:
        lines.append(f"from {RUNTIME_MODULE} import (")
        lines.extend(f"    {_imported(n)}," for n in runtime_names)
        lines.append(")")
    if import_prefix is not None:
        lines.extend(import_lines(r.external, import_prefix))
    if r.uses_sequence:
        lines += [
            "",
            f"if {_S('TYPE_CHECKING')}:",
            f"    from collections.abc import {_imported('Sequence')}",
        ]
    lines.append("")
    lines.append(
        f"__all__ = [{', '.join(_string_literal(n) for n in sorted(set(r.local.values())))}]"
    )
    return "\n".join(lines)


def _S(name: str) -> str:
    """A placeholder for a module-level helper name, resolved by :func:`_resolve_symbols`."""
    return f"\x00{name}\x00"


def _imported(name: str) -> str:
    """``Name`` or ``Name as _Name`` in an import list (placeholder form)."""
    return f"{name}\x01{name}\x01"


def _as(name: str) -> str:
    return f"\x02{name}\x02"


def _resolve_symbols(source: str, taken: set[str]) -> str:
    """Replace placeholders: a helper whose name a class, field or constant of the module uses
    is imported under a leading-underscore alias instead."""

    def final(name: str) -> str:
        return f"_{name}" if name in taken else name

    def imported(match: re.Match[str]) -> str:
        name = match.group(1)
        return f"{name} as _{name}" if name in taken else name

    def module_alias(match: re.Match[str]) -> str:
        name = match.group(1)
        return f" as {final(name)}" if name in taken or name == "np" else ""

    source = re.sub("\x00(\\w+)\x00", lambda m: final(m.group(1)), source)
    source = re.sub("(\\w+)\x01\\w+\x01", imported, source)
    return re.sub("\x02(\\w+)\x02", module_alias, source)


def import_lines(external: dict[str, str], prefix_of: Callable[[str], str]) -> Iterable[str]:
    """``from <module> import <Class> [as <alias>]`` lines for a module's external names."""
    for alias, canonical in sorted(external.items(), key=lambda kv: (module_name_of(kv[1]), kv[0])):
        module = module_name_of(canonical, prefix_of(canonical))
        short = canonical.rsplit("/", 1)[-1]
        yield f"from {module} import {short}" + (f" as {alias}" if alias != short else "")
