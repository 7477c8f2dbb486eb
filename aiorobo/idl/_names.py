"""Name rules of ROS 2 interfaces (rosidl's regexes) and canonical-name helpers."""

from __future__ import annotations

import keyword
import re

from aiorobo._errors import InterfaceError

__all__ = [
    "INTERFACE_KINDS",
    "PYDANTIC_NAMES",
    "display_name",
    "is_valid_constant_name",
    "is_valid_field_name",
    "is_valid_package_name",
    "is_valid_type_name",
    "reserved_field_name",
    "split_canonical",
]

#: The three namespaces of an interface package, by file extension.
INTERFACE_KINDS: dict[str, str] = {".msg": "msg", ".srv": "srv", ".action": "action"}

_PACKAGE_OR_FIELD = re.compile(r"(?!.*__)(?!.*_$)[a-z][a-z0-9_]*")
_TYPE = re.compile(r"[A-Z][A-Za-z0-9]*")
#: Same language as rosidl's ``^[A-Z]([A-Z0-9_]?[A-Z0-9]+)*$`` without its exponential backtracking.
_CONSTANT = re.compile(r"[A-Z](?:_?[A-Z0-9])*")
#: rosidl strips one of these suffixes before checking a referenced type's name.
_REFERENCE_SUFFIXES = ("_Request", "_Response", "_Goal", "_Result", "_Feedback")
#: Suffixes a canonical (derived) type name may carry, possibly chained.
_DERIVED_SUFFIX = re.compile(
    r"(?:_(?:SendGoal|GetResult))?(?:_(?:Request|Response|Event))?"
    r"|_(?:Goal|Result|Feedback|FeedbackMessage)"
)


def is_valid_package_name(name: str) -> bool:
    """True for a valid package name (``std_msgs``)."""
    return _PACKAGE_OR_FIELD.fullmatch(name) is not None


def is_valid_field_name(name: str) -> bool:
    """True for a valid field name: lowercase, digits, single inner underscores."""
    return _PACKAGE_OR_FIELD.fullmatch(name) is not None


#: Public attributes of pydantic's BaseModel that are valid field names (pydantic 2's
#: deprecated v1 methods); a field of that name would shadow them. ``model_*`` is refused too.
#: (A test checks that this covers every such attribute of the installed pydantic.)
PYDANTIC_NAMES = frozenset(
    {
        "construct",
        "copy",
        "dict",
        "from_orm",
        "json",
        "parse_file",
        "parse_obj",
        "parse_raw",
        "schema",
        "schema_json",
        "update_forward_refs",
        "validate",
    }
)


def reserved_field_name(name: str) -> str | None:
    """Why a valid field name cannot be a Python message attribute, or None when it can.

    Python keywords and ``self`` cannot be attributes or arguments (Jazzy's Python generator
    cannot use them either). Messages are pydantic models: ``model_*`` is the namespace
    pydantic reserves for its own methods and settings (``model_config``, ``model_dump``...),
    and the names in :data:`PYDANTIC_NAMES` are methods a field would shadow.
    """
    if keyword.iskeyword(name) or name == "self":
        return f"{name!r} is reserved in Python (a keyword or 'self'); rename the field"
    if name.startswith("model_") or name in PYDANTIC_NAMES:
        return (
            f"{name!r} is reserved by pydantic, which aiorobo messages are built on "
            "(its 'model_' namespace and BaseModel's methods); rename the field"
        )
    return None


def is_valid_constant_name(name: str) -> bool:
    """True for a valid constant name (``STATUS_UNKNOWN``)."""
    return _CONSTANT.fullmatch(name) is not None


def is_valid_type_name(name: str, *, derived: bool = False) -> bool:
    """True for a valid message type name.

    As rosidl does for references, one suffix (``_Request``, ``_Goal``...) is stripped first.
    With ``derived=True`` the whole chain of derived suffixes is accepted
    (``Fibonacci_SendGoal_Event``), as canonical names of derived types need.
    """
    if derived:
        match = _TYPE.match(name)
        return match is not None and _DERIVED_SUFFIX.fullmatch(name, match.end()) is not None
    for suffix in _REFERENCE_SUFFIXES:
        if name.endswith(suffix):
            name = name[: -len(suffix)]
            break
    return _TYPE.fullmatch(name) is not None


def split_canonical(
    name: str, kinds: tuple[str, ...] = ("msg", "srv", "action"), *, path: str | None = None
) -> tuple[str, str, str]:
    """Split and check a canonical name ``pkg/kind/Type``; InterfaceError when it is not one."""
    parts = name.split("/") if isinstance(name, str) else []
    problem = ""
    if len(parts) != 3:
        problem = f"type name {name!r} is not of the form 'pkg/{kinds[0]}/Name'"
    elif not is_valid_package_name(parts[0]):
        problem = f"invalid package name {parts[0]!r} in type name {name!r}"
    elif parts[1] not in kinds:
        expected = " or ".join(repr(k) for k in kinds)
        problem = f"type name {name!r}: namespace must be {expected}, not {parts[1]!r}"
    elif not is_valid_type_name(parts[2], derived=True):
        problem = f"invalid type name {parts[2]!r} in {name!r}"
    if problem:
        raise InterfaceError(problem, path=path)
    return parts[0], parts[1], parts[2]


def display_name(canonical: str) -> str:
    """The name as .msg files and ``MSG:`` lines write it: ``pkg/Type`` for the msg namespace.

    Types of the srv and action namespaces keep all three parts (``pkg/srv/X_Request``), since
    a two-part name always means the msg namespace.
    """
    package, kind, short = canonical.split("/")
    return f"{package}/{short}" if kind == "msg" else canonical
