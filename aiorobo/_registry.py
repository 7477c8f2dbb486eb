"""Finding interface classes by ROS name; user packages and definitions loaded at runtime.

``get_interface("std_msgs/msg/String")`` imports the shipped class lazily; types loaded with
:func:`load_interfaces` or :func:`interface_from_definition` are registered here too.
"""

from __future__ import annotations

import difflib
import importlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from aiorobo import idl
from aiorobo._errors import InterfaceError
from aiorobo.codegen import build_classes, shipped_root

__all__ = [
    "as_message_type",
    "get_interface",
    "interface_from_definition",
    "load_interfaces",
    "message_definition",
    "register_interfaces",
    "type_hash",
    "type_name",
]

_KINDS = ("msg", "srv", "action")
_RUNTIME: dict[str, type] = {}


def register_interfaces(classes: Mapping[str, type], *, replace: bool = False) -> None:
    """Make classes findable by :func:`get_interface` (keeps known ones unless ``replace``)."""
    for name, cls in classes.items():
        if replace or name not in _RUNTIME:
            _RUNTIME[name] = cls


def _candidates(name: str) -> list[str]:
    text = name.strip()
    if "::" in text:  # DDS spelling: pkg::msg::dds_::Name_
        parts = [p for p in text.split("::") if p != "dds_"]
        if len(parts) == 3:
            text = "/".join((parts[0], parts[1], parts[2].removesuffix("_")))
    parts = text.split("/")
    if len(parts) == 3 and parts[1] in _KINDS:
        return [text]
    if len(parts) == 2:
        return [f"{parts[0]}/{kind}/{parts[1]}" for kind in _KINDS]
    raise InterfaceError(
        f"invalid interface name {name!r}: expected 'pkg/msg/Name', 'pkg/srv/Name', "
        "'pkg/action/Name' or 'pkg/Name'"
    )


def _shipped(canonical: str) -> type | None:
    package, kind, short = canonical.split("/")
    if not (shipped_root() / package / kind / "__init__.py").exists():
        return None
    module = importlib.import_module(f"interfaces.{package}.{kind}")
    found = getattr(module, short, None)
    return found if isinstance(found, type) else None


def get_interface(name: str) -> type[Any]:
    """The message, service or action class of a ROS name.

    Accepts ``"std_msgs/msg/String"``, ``"std_msgs/String"`` (msg, then srv, then action),
    derived names (``"example_interfaces/srv/AddTwoInts_Request"``) and the DDS spelling.
    InterfaceError (with close names) when it is unknown.
    """
    candidates = _candidates(name)
    for canonical in candidates:
        found = _RUNTIME.get(canonical) or _shipped(canonical)
        if found is not None:
            return found
    close = difflib.get_close_matches(candidates[0], _known_names(), n=3, cutoff=0.6)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    raise InterfaceError(
        f"unknown interface type {name!r}{hint} (user packages: aiorobo.load_interfaces(path))"
    )


def as_message_type(value: Any, role: str) -> type[Any]:
    """The message class that a publisher or subscription (``role``, for the error) is given:
    a :class:`~aiorobo.Message` subclass, or its type name (``"std_msgs/msg/String"``), which
    is looked up. A service or action type, or anything else, is a TypeError that says what to
    pass instead."""
    from aiorobo._message import Action, Message, Service

    cls = get_interface(value) if isinstance(value, str) else value
    if isinstance(cls, type) and issubclass(cls, Message):
        return cls
    if isinstance(cls, type) and issubclass(cls, Service):
        name = cls.__name__
        raise TypeError(
            f"{role} needs a message type; {name} is a service type: "
            f"use {name}.Request or {name}.Response"
        )
    if isinstance(cls, type) and issubclass(cls, Action):
        name = cls.__name__
        raise TypeError(
            f"{role} needs a message type; {name} is an action type: "
            f"use {name}.Goal, {name}.Result or {name}.Feedback"
        )
    raise TypeError(
        f"{role} needs a message class such as String, or its type name such as "
        f"'std_msgs/msg/String', not {value!r}"
    )


def _known_names() -> list[str]:
    names = set(_RUNTIME)
    root = shipped_root()
    for package in sorted(p.name for p in root.iterdir() if (p / "__init__.py").exists()):
        for kind in _KINDS:
            if (root / package / kind / "__init__.py").exists():
                module = importlib.import_module(f"interfaces.{package}.{kind}")
                names.update(f"{package}/{kind}/{n}" for n in getattr(module, "__all__", ()))
    return sorted(names)


def _ros_attribute(obj: object, attribute: str) -> str:
    value = getattr(obj, attribute, None)
    if not isinstance(value, str) or not value:
        what = obj.__name__ if isinstance(obj, type) else type(obj).__name__
        raise InterfaceError(f"{what} is not a ROS interface type (no {attribute})")
    return value


def type_name(cls_or_msg: object) -> str:
    """The canonical ROS name of a class or message (``"std_msgs/msg/String"``)."""
    return _ros_attribute(cls_or_msg, "__ros_type__")


def type_hash(cls_or_msg: object) -> str:
    """The RIHS01 type hash of a class or message."""
    return _ros_attribute(cls_or_msg, "__ros_hash__")


def _spec_lookup(name: str) -> idl.Spec:
    spec: idl.Spec = get_interface(name).__ros_spec__
    return spec


def message_definition(cls: object) -> str:
    """The concatenated ros2msg text of a message type, as rosbag2 and MCAP store it."""
    return idl.concatenate_definition(type_name(cls), _spec_lookup)


def interface_from_definition(name: str, text: str) -> type[Any]:
    """The class of ``name`` built from a concatenated ros2msg definition (an MCAP schema).

    Nested types equal (by hash) to known ones reuse the known classes; new ones are built
    and registered when their name is not known yet.
    """
    specs = idl.parse_definition(name, text)
    canonical = _candidates(name)[0] if name.count("/") == 2 else next(iter(specs))
    classes = build_classes(specs, resolve=get_interface)
    for spec_name, cls in classes.items():
        try:
            get_interface(spec_name)
        except InterfaceError:
            _RUNTIME[spec_name] = cls
    return classes[canonical]


def load_interfaces(path: str | os.PathLike[str]) -> dict[str, type[Any]]:
    """Load a user folder laid out like a ROS interface package (or a folder of packages).

    Builds a class for every message, service and action in it (and their derived types),
    registers them for :func:`get_interface`, and returns them by canonical name.
    """
    root = Path(path)
    own = idl.load_tree(root, resolve=False)
    if not len(own):
        raise InterfaceError("no .msg, .srv or .action files found", path=str(root))
    classes = build_classes(dict(own), resolve=get_interface, reuse_known=False)
    register_interfaces(classes, replace=True)
    return classes
