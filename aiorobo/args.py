"""ROS 2 command-line arguments (``--ros-args ... --``) and YAML parameter files.

``parse_ros_args`` follows rcl's ``rcl_parse_arguments``: ROS arguments live between
``--ros-args`` and ``--`` (or the end), everything else is handed back in
:attr:`RosArgs.remaining`. Parameter values are YAML, read as rcl reads them (``1`` int, ``1.0``
and ``1e3`` float, ``true`` bool, ``[1, 2]`` list, anything else a string). Parameter files use
rcl's format: node names (``talker``, ``/ns/talker``, ``/**``, ``/*/talker``) each holding a
``ros__parameters`` mapping, nested mappings flattened to dotted names.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from aiorobo._errors import ArgumentError, InvalidNameError, ParameterError
from aiorobo.names import RemapRule, parse_remap, resolve_node, validate_namespace
from aiorobo.params._values import normalize_value, public_value, validate_parameter_name

__all__ = [
    "LOG_LEVELS",
    "ArgumentError",
    "ParameterEntry",
    "RosArgs",
    "load_parameter_file",
    "match_node_pattern",
    "parameter_overrides",
    "parse_param_assignment",
    "parse_param_rule",
    "parse_param_value",
    "parse_parameter_file",
    "parse_ros_args",
    "remove_ros_args",
]

ROS_ARGS_FLAG = "--ros-args"
ROS_ARGS_END = "--"
ALL_NODES = "/**"
PARAMETERS_KEY = "ros__parameters"
LOG_LEVELS = {
    "UNSET": "UNSET",
    "DEBUG": "DEBUG",
    "INFO": "INFO",
    "WARN": "WARN",
    "WARNING": "WARN",
    "ERROR": "ERROR",
    "FATAL": "FATAL",
}
_VALUE_FLAGS = {
    "-r": "remap",
    "--remap": "remap",
    "-p": "param",
    "--param": "param",
    "--params-file": "params_file",
    "-e": "enclave",
    "--enclave": "enclave",
    "--log-level": "log_level",
    "--log-config-file": "log_config_file",
    "--log-file-name": "log_file_name",
}
_SWITCHES = {
    f"--{state}-{what}-logs": (what.replace("-", "_"), state == "enable")
    for state in ("enable", "disable")
    for what in ("stdout", "rosout", "external-lib")
}
_PATTERN_TOKEN = re.compile(r"\*\*?|[A-Za-z_][A-Za-z0-9_]*")


class _RosYamlLoader(yaml.SafeLoader):
    """YAML 1.1 as rcl's parser sees it: ``1e3`` is a float, dates stay strings."""


_RosYamlLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != "tag:yaml.org,2002:timestamp"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_RosYamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


@dataclass(frozen=True, slots=True)
class ParameterEntry:
    """Parameter values for the nodes matching ``pattern`` (``/**`` for every node)."""

    pattern: str
    values: Mapping[str, object]
    source: str = ""


@dataclass(frozen=True, slots=True)
class RosArgs:
    """The parsed command line; ``parameters`` keeps ``-p`` and file entries in order."""

    remaining: tuple[str, ...] = ()
    remaps: tuple[RemapRule, ...] = ()
    parameters: tuple[ParameterEntry, ...] = ()
    params_files: tuple[str, ...] = ()
    log_level: str | None = None
    logger_levels: Mapping[str, str] = field(default_factory=dict)
    log_config_file: str | None = None
    log_file_name: str | None = None
    stdout_logs: bool | None = None
    rosout_logs: bool | None = None
    external_lib_logs: bool | None = None
    enclave: str | None = None

    def _special(self, match: str) -> str | None:
        rule = next((r for r in self.remaps if r.match == match and r.node is None), None)
        return None if rule is None else rule.replacement

    @property
    def node_name(self) -> str | None:
        """The name given by an unprefixed ``__node:=`` rule, if any."""
        return self._special("__node")

    @property
    def namespace(self) -> str | None:
        """The namespace given by an unprefixed ``__ns:=`` rule, if any."""
        return self._special("__ns")

    def resolve_node(self, node_name: str, namespace: str) -> tuple[str, str]:
        """The node's final ``(name, namespace)`` after the ``__node``/``__ns`` rules."""
        return resolve_node(node_name, namespace, self.remaps)

    def parameter_overrides(self, node_fqn: str) -> dict[str, object]:
        """The override values for the node ``node_fqn`` (later entries win)."""
        return parameter_overrides(self.parameters, node_fqn)


def _check_value(name: str, value: object) -> object:
    if value is None:
        raise ParameterError(f"parameter {name!r} has no value")
    if isinstance(value, list) and not value:
        return []
    try:
        return public_value(normalize_value(value)[1])
    except ParameterError as error:
        raise ParameterError(f"parameter {name!r}: {error}") from None


def parse_param_value(text: str, *, name: str = "value") -> object:
    """Read one parameter value written as YAML, the way ``-p name:=value`` does."""
    try:
        value = yaml.load(text, Loader=_RosYamlLoader)
    except yaml.YAMLError as error:
        raise ParameterError(f"parameter {name!r}: {text!r} is not valid YAML: {error}") from None
    return _check_value(name, value)


def parse_param_assignment(text: str) -> tuple[str, object]:
    """``"name:=value"`` -> ``(name, value)`` with the value read as YAML."""
    if ":=" not in text:
        raise ParameterError(f"parameter assignment {text!r} has no ':=' (write name:=value)")
    name, value = text.split(":=", 1)
    validate_parameter_name(name)
    return name, parse_param_value(value, name=name)


def parse_param_rule(text: str) -> tuple[str, str, object]:
    """``"[node:]name:=value"`` -> ``(node pattern, name, value)``; the pattern is ``/**``
    without a node prefix, else the node name (which, as in rcl, matches ``/node`` only)."""
    pattern = ALL_NODES
    head, sep, _ = text.partition(":=")
    if sep and ":" in head:
        node, rest = text.split(":", 1)
        if not _PATTERN_TOKEN.fullmatch(node):
            raise ParameterError(f"parameter rule {text!r}: invalid node name {node!r}")
        pattern, text = node, rest
    name, value = parse_param_assignment(text)
    return pattern, name, value


def _pattern_from(parts: Sequence[str], where: str) -> str:
    tokens = [token for part in parts for token in part.split("/") if token]
    for token in tokens:
        if not _PATTERN_TOKEN.fullmatch(token):
            raise ParameterError(
                f"{where}: invalid node name token {token!r} (use names, '*' or '**')"
            )
    return "/" + "/".join(tokens)


@functools.lru_cache(maxsize=256)
def _pattern_regex(pattern: str) -> re.Pattern[str]:
    parts = []
    for token in (t for t in pattern.split("/") if t):
        if token == "**":
            parts.append(r"(?:/[A-Za-z0-9_]+)*")
        elif token == "*":
            parts.append(r"/[A-Za-z0-9_]+")
        else:
            parts.append("/" + re.escape(token))
    return re.compile("".join(parts))


def match_node_pattern(pattern: str, node_fqn: str) -> bool:
    """Whether a parameter-file node key applies to the node (``*`` one token, ``**`` any)."""
    if not pattern.startswith("/"):
        pattern = "/" + pattern
    return _pattern_regex(pattern).fullmatch(node_fqn) is not None


def _read_source(path_or_text: str | os.PathLike[str]) -> tuple[str, str]:
    if isinstance(path_or_text, str):
        looks_like_text = "\n" in path_or_text or (
            ":" in path_or_text
            and not path_or_text.endswith((".yaml", ".yml"))
            and not os.path.exists(path_or_text)
        )
        if looks_like_text:
            return path_or_text, "<parameters>"
    path = Path(path_or_text)
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except OSError as error:
        raise ParameterError(
            f"cannot read parameter file {str(path)!r}: {error.strerror}"
        ) from None


def parse_parameter_file(path_or_text: str | os.PathLike[str]) -> list[ParameterEntry]:
    """The entries of a ROS 2 parameter file (a path, or the YAML text itself), in order."""
    text, source = _read_source(path_or_text)
    loader = _RosYamlLoader(text)
    try:
        root = loader.get_single_node()
        entries: list[ParameterEntry] = []
        if root is None:
            return entries
        if not isinstance(root, yaml.MappingNode):
            raise ParameterError(f"{source}: expected a mapping of node names at the top level")
        _walk_nodes(loader, root, [], source, entries)
        return entries
    except yaml.YAMLError as error:
        raise ParameterError(f"{source}: invalid YAML: {error}") from None
    finally:
        loader.dispose()


def _key(node: yaml.Node, source: str) -> str:
    where = f"{source}:{node.start_mark.line + 1}"
    if not isinstance(node, yaml.ScalarNode):
        raise ParameterError(f"{where}: a key must be a plain name")
    return str(node.value)


def _walk_nodes(
    loader: _RosYamlLoader,
    mapping: yaml.MappingNode,
    path: list[str],
    source: str,
    entries: list[ParameterEntry],
) -> None:
    for key_node, value_node in mapping.value:
        key = _key(key_node, source)
        where = f"{source}:{key_node.start_mark.line + 1}"
        if key == PARAMETERS_KEY:
            if not path:
                raise ParameterError(f"{where}: '{PARAMETERS_KEY}' must be under a node name")
            values: dict[str, object] = {}
            _flatten(loader, value_node, "", source, values)
            entries.append(ParameterEntry(_pattern_from(path, where), values, where))
        elif isinstance(value_node, yaml.MappingNode):
            _walk_nodes(loader, value_node, [*path, key], source, entries)
        else:
            node = "/".join([*path, key])
            raise ParameterError(
                f"{where}: expected '{PARAMETERS_KEY}:' (or a nested node name) under {node!r}"
            )


def _flatten(
    loader: _RosYamlLoader, node: yaml.Node, prefix: str, source: str, out: dict[str, object]
) -> None:
    where = f"{source}:{node.start_mark.line + 1}"
    if isinstance(node, yaml.ScalarNode) and not prefix and node.tag.endswith(":null"):
        return  # an empty 'ros__parameters:'
    if not isinstance(node, yaml.MappingNode):
        raise ParameterError(f"{where}: '{prefix or PARAMETERS_KEY}' must hold a mapping")
    for key_node, value_node in node.value:
        name = f"{prefix}.{_key(key_node, source)}" if prefix else _key(key_node, source)
        item_where = f"{source}:{key_node.start_mark.line + 1}"
        try:
            validate_parameter_name(name)
            if isinstance(value_node, yaml.MappingNode):
                _flatten(loader, value_node, name, source, out)
                continue
            out[name] = _check_value(name, loader.construct_object(value_node, deep=True))
        except ParameterError as error:
            if str(error).startswith(source):
                raise
            raise ParameterError(f"{item_where}: {error}") from None


def parameter_overrides(entries: Sequence[ParameterEntry], node_fqn: str) -> dict[str, object]:
    """Merge the entries that match ``node_fqn``, in order (a later entry wins)."""
    values: dict[str, object] = {}
    for entry in entries:
        if match_node_pattern(entry.pattern, node_fqn):
            values.update(entry.values)
    return values


def load_parameter_file(path_or_text: str | os.PathLike[str], node_fqn: str) -> dict[str, object]:
    """The parameters a file gives the node ``node_fqn`` (entries apply in file order)."""
    return parameter_overrides(parse_parameter_file(path_or_text), node_fqn)


def _log_level(value: str) -> tuple[str | None, str]:
    logger, sep, level = value.rpartition(":=")
    if sep and not logger:
        raise ArgumentError(f"--log-level {value!r}: empty logger name before ':='")
    canonical = LOG_LEVELS.get(level.strip().upper())
    if canonical is None:
        raise ArgumentError(
            f"--log-level {value!r}: unknown level {level!r} "
            "(use debug, info, warn, error, fatal or unset)"
        )
    return (logger or None), canonical


def parse_ros_args(argv: Sequence[str]) -> RosArgs:
    """Split ``argv`` into ROS arguments (inside ``--ros-args`` sections) and the rest."""
    remaining: list[str] = []
    remaps: list[RemapRule] = []
    entries: list[ParameterEntry] = []
    files: list[str] = []
    logger_levels: dict[str, str] = {}
    settings: dict[str, object] = {}
    unknown: list[str] = []
    inside = False
    index = 0
    while index < len(argv):
        arg = argv[index]
        index += 1
        if not inside:
            if arg == ROS_ARGS_FLAG:
                inside = True
            else:
                remaining.append(arg)
            continue
        if arg == ROS_ARGS_FLAG:
            continue
        if arg == ROS_ARGS_END:
            inside = False
            continue
        if arg in _SWITCHES:
            what, enabled = _SWITCHES[arg]
            settings[f"{what}_logs"] = enabled
            continue
        kind = _VALUE_FLAGS.get(arg)
        if kind is None:
            unknown.append(arg)
            continue
        if index >= len(argv):
            raise ArgumentError(f"{arg} needs a value after it")
        value = argv[index]
        index += 1
        if kind == "remap":
            remaps.append(parse_remap(value))
        elif kind == "param":
            pattern, name, parsed = parse_param_rule(value)
            entries.append(ParameterEntry(pattern, {name: parsed}, f"{arg} {value}"))
        elif kind == "params_file":
            files.append(value)
            entries.extend(parse_parameter_file(Path(value)))
        elif kind == "enclave":
            if not value.startswith("/"):
                raise InvalidNameError(f"invalid enclave {value!r}: must start with '/'")
            settings["enclave"] = validate_namespace(value)
        elif kind == "log_level":
            logger, level = _log_level(value)
            if logger is None:
                settings["log_level"] = level
            else:
                logger_levels[logger] = level
        else:
            settings[kind] = value
    if unknown:
        raise ArgumentError(
            f"unknown ROS arguments: {' '.join(unknown)} (known: -r/--remap, -p/--param, "
            "--params-file, -e/--enclave, --log-level, --log-config-file, --log-file-name, "
            "--enable-/--disable-{stdout,rosout,external-lib}-logs; end ROS arguments with '--')"
        )
    return RosArgs(
        remaining=tuple(remaining),
        remaps=tuple(remaps),
        parameters=tuple(entries),
        params_files=tuple(files),
        logger_levels=logger_levels,
        **settings,  # type: ignore[arg-type]
    )


def remove_ros_args(argv: Sequence[str]) -> list[str]:
    """``argv`` without its ROS arguments (like ``rclpy.utilities.remove_ros_args``)."""
    return list(parse_ros_args(argv).remaining)
