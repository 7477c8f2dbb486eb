"""Finding the nodes that ``aiorobo run`` and ``aiorobo launch`` start.

A target is ``module:attribute`` or ``path/to/file.py:attribute``; the attribute is a
:class:`~aiorobo.Node`, a list of nodes, or a callable returning either (called with no
arguments, or with ``args=`` when it takes such a parameter: pass them on to
``Node(..., args=args)`` so that ``declare_parameter`` sees the overrides). ROS-style rules
(remaps, parameters, ``__node``/``__ns``) are applied to every node before it starts.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import itertools
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import yaml

from aiorobo import LoopRunningError, Node, TargetError
from aiorobo.args import parse_ros_args

__all__ = ["TargetError", "load_nodes", "ros_argv"]

_fresh_ids = itertools.count(1)
_used: set[int] = set()


def _split(target: str) -> tuple[str, str]:
    module, sep, attribute = target.rpartition(":")
    if not sep or not module or not attribute:
        raise TargetError(
            f"invalid node target {target!r}: write module:attribute "
            "(e.g. my_robot.talker:node) or path/to/file.py:attribute"
        )
    return module, attribute


def _load_file(path: Path, fresh: bool) -> ModuleType:
    if not path.exists():
        raise TargetError(f"no such file: {path}")
    name = f"_aiorobo_target_{path.stem}_{next(_fresh_ids)}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise TargetError(f"cannot load {path} as a Python module")
    module = importlib.util.module_from_spec(spec)
    _execute(spec.loader, module, str(path))
    return module


def _execute(loader: Any, module: ModuleType, where: str) -> None:
    """Run a target module's code; a module that calls ``aiorobo.run()`` when imported gets
    one line that explains the ``__main__`` guard."""
    try:
        loader.exec_module(module)
    except LoopRunningError:
        raise TargetError(
            f"{where} calls aiorobo.run() when it is imported; put that call under "
            '`if __name__ == "__main__":` so that `aiorobo run` can import the node'
        ) from None


def _load_module(name: str, fresh: bool) -> ModuleType:
    try:
        if not fresh:
            try:
                return importlib.import_module(name)
            except LoopRunningError:
                sys.modules.pop(name, None)
                raise TargetError(
                    f"module {name!r} calls aiorobo.run() when it is imported; put that call "
                    'under `if __name__ == "__main__":` so that `aiorobo run` can import the node'
                ) from None
        spec = importlib.util.find_spec(name)
    except ModuleNotFoundError as error:
        raise TargetError(f"cannot import module {name!r}: {error}") from None
    if spec is None or spec.loader is None:
        raise TargetError(f"cannot import module {name!r}")
    module = importlib.util.module_from_spec(spec)
    _execute(spec.loader, module, name)
    return module


def _module(module: str, base: Path | None, fresh: bool) -> ModuleType:
    if module.endswith(".py") or "/" in module:
        path = Path(module)
        if not path.is_absolute() and base is not None:
            path = base / path
        return _load_file(path, fresh)
    for folder in (str(Path.cwd()), str(base) if base is not None else None):
        if folder is not None and folder not in sys.path:
            sys.path.insert(0, folder)
    return _load_module(module, fresh)


def _as_nodes(value: Any, target: str) -> list[Node]:
    if isinstance(value, Node):
        return [value]
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, Node) for v in value):
        return list(value)
    raise TargetError(
        f"{target} is {type(value).__name__}, not a Node, a list of nodes, "
        "or a function returning them"
    )


def load_nodes(target: str, argv: Sequence[str] = (), *, base: Path | None = None) -> list[Node]:
    """New nodes from ``target`` with the ROS arguments ``argv`` applied.

    A module-level node instance runs once; asking for it again (a second launch entry, or a
    respawn) loads a fresh copy of its module.
    """
    module_name, attribute = _split(target)
    module = _module(module_name, base, fresh=False)
    value = getattr(module, attribute, None)
    if value is None:
        raise TargetError(f"module {module_name!r} has no attribute {attribute!r}")
    if isinstance(value, (Node, list, tuple)) and any(id(n) in _used for n in _iter(value)):
        value = getattr(_module(module_name, base, fresh=True), attribute)
    if callable(value) and not isinstance(value, Node):
        value = value(args=list(argv)) if _takes_args(value) else value()
    nodes = _as_nodes(value, target)
    ros_args = parse_ros_args(list(argv))
    if ros_args.remaining:
        raise TargetError(f"unexpected arguments: {' '.join(ros_args.remaining)}")
    if len(nodes) > 1 and (ros_args.node_name is not None):
        raise TargetError(f"{target} gives {len(nodes)} nodes: a node name cannot apply to all")
    for node in nodes:
        _used.add(id(node))
        node.apply_args(ros_args)
    return nodes


def _takes_args(factory: Any) -> bool:
    try:
        return "args" in inspect.signature(factory).parameters
    except (TypeError, ValueError):
        return False


def _iter(value: Any) -> list[Any]:
    return list(value) if isinstance(value, (list, tuple)) else [value]


def _value_text(value: object) -> str:
    if isinstance(value, str):
        return value
    text: str = yaml.safe_dump(value, default_flow_style=True).strip()
    return text.removesuffix("\n...").removesuffix("...").strip()


def ros_argv(
    *,
    name: str | None = None,
    namespace: str | None = None,
    remaps: Mapping[str, str] | Sequence[str] = (),
    parameters: Mapping[str, object] | Sequence[str] = (),
    params_files: Sequence[str] = (),
    extra: Sequence[str] = (),
) -> list[str]:
    """The ``--ros-args`` list for these settings (``extra`` appended inside it)."""
    argv = ["--ros-args"]
    rules = [f"{k}:={v}" for k, v in remaps.items()] if isinstance(remaps, Mapping) else remaps
    for rule in rules:
        argv += ["-r", rule]
    if isinstance(parameters, Mapping):
        assignments = [f"{k}:={_value_text(v)}" for k, v in parameters.items()]
    else:
        assignments = list(parameters)
    for path in params_files:
        argv += ["--params-file", path]
    for assignment in assignments:
        argv += ["-p", assignment]
    if name:
        argv += ["-r", f"__node:={name}"]
    if namespace:
        argv += ["-r", f"__ns:={namespace if namespace.startswith('/') else '/' + namespace}"]
    argv += [a for a in extra if a != "--ros-args"]
    return argv
