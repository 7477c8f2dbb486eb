"""ROS 2 names: validate, expand and remap node, namespace, topic and service names.

Pure functions following rmw's and rcl's rules (``rmw_validate_node_name``,
``rmw_validate_namespace``, ``rmw_validate_full_topic_name``, ``rcl_validate_topic_name``,
``rcl_expand_topic_name`` and rcl's remapping). Service names follow the topic rules.
Every failure raises :class:`aiorobo.InvalidNameError` naming the character, its index and
the rule it breaks.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Literal, NoReturn

from aiorobo._errors import InvalidNameError

__all__ = [
    "NAMESPACE_MAX_LENGTH",
    "NODE_NAME_MAX_LENGTH",
    "TOPIC_NAME_MAX_LENGTH",
    "RemapKind",
    "RemapRule",
    "apply_remaps",
    "expand_topic_name",
    "fully_qualified_node_name",
    "hidden",
    "parse_remap",
    "remap_namespace",
    "remap_node_name",
    "resolve_name",
    "resolve_node",
    "validate_full_name",
    "validate_namespace",
    "validate_node_name",
    "validate_service_name",
    "validate_topic_name",
]

NODE_NAME_MAX_LENGTH = 255
"""rmw's limit on node names (``RMW_NODE_NAME_MAX_NAME_LENGTH``)."""
TOPIC_NAME_MAX_LENGTH = 255 - 8
"""rmw's limit on fully qualified topic names: 255 less 8 reserved for DDS prefixes."""
NAMESPACE_MAX_LENGTH = TOPIC_NAME_MAX_LENGTH - 2
"""rmw's limit on namespaces: room is left for the shortest topic, ``/X``."""

RemapKind = Literal["any", "topic", "service"]

_SUBSTITUTION = re.compile(r"\{([^{}]*)\}")
# Fast paths: names these match are valid; anything else goes through the checks that explain.
_WORD = r"[A-Za-z_][A-Za-z0-9_]*"
_TOKEN = rf"(?:[A-Za-z_]|\{{{_WORD}\}})(?:[A-Za-z0-9_]|\{{{_WORD}\}})*"
_VALID_NODE = re.compile(_WORD)
_VALID_FULL = re.compile(rf"(?:/{_WORD})+")
_VALID_TOPIC = re.compile(rf"~(?:/{_TOKEN})*|/?{_TOKEN}(?:/{_TOKEN})*")
_NODE_RULE = "__node"
_NAMESPACE_RULE = "__ns"
_URL_PREFIXES: dict[str, RemapKind] = {"rostopic://": "topic", "rosservice://": "service"}


def _is_word_char(char: str) -> bool:
    """ASCII letters, digits and ``_`` (rcutils_isalnum_no_locale plus underscore)."""
    return char == "_" or ("a" <= char <= "z") or ("A" <= char <= "Z") or ("0" <= char <= "9")


def _fail(kind: str, name: str, rule: str, index: int | None = None) -> NoReturn:
    where = ""
    if index is not None and 0 <= index < len(name):
        where = f" (character {name[index]!r} at index {index})"
    raise InvalidNameError(f"invalid {kind} {name!r}{where}: {rule}")


def _require_str(kind: str, name: object) -> str:
    if not isinstance(name, str):
        raise InvalidNameError(f"invalid {kind} {name!r}: must be a str, not {type(name).__name__}")
    return name


def validate_node_name(name: str) -> str:
    """Check a node name (one token: letters, digits, ``_``; no leading digit); return it."""
    name = _require_str("node name", name)
    if _VALID_NODE.fullmatch(name) and len(name) <= NODE_NAME_MAX_LENGTH:
        return name
    return _check_node_name(name)


def _check_node_name(name: str) -> str:
    if not name:
        _fail("node name", name, "must not be empty")
    for index, char in enumerate(name):
        if not _is_word_char(char):
            hint = " (give the namespace separately)" if char == "/" else ""
            _fail("node name", name, f"may contain only letters, digits and '_'{hint}", index)
    if name[0].isdigit():
        _fail("node name", name, "must not start with a number", 0)
    if len(name) > NODE_NAME_MAX_LENGTH:
        _fail("node name", name, f"must not be longer than {NODE_NAME_MAX_LENGTH} characters")
    return name


def validate_full_name(name: str, *, kind: str = "topic name") -> str:
    """Check a fully qualified topic/service name (rmw's rule); return it unchanged."""
    name = _require_str(kind, name)
    if _VALID_FULL.fullmatch(name) and len(name) <= TOPIC_NAME_MAX_LENGTH:
        return name
    return _check_full_name(name, kind)


def _check_full_name(name: str, kind: str) -> str:
    if not name:
        _fail(kind, name, "must not be empty")
    if name[0] != "/":
        _fail(kind, name, "must be absolute: a fully qualified name starts with '/'", 0)
    if name[-1] == "/":
        _fail(kind, name, "must not end with '/'", len(name) - 1)
    for index, char in enumerate(name):
        if char != "/" and not _is_word_char(char):
            _fail(kind, name, "may contain only letters, digits, '_' and '/'", index)
    for index in range(len(name) - 1):
        if name[index] == "/":
            if name[index + 1] == "/":
                _fail(kind, name, "must not contain repeated '/'", index + 1)
            if name[index + 1].isdigit():
                _fail(kind, name, "a name token must not start with a number", index + 1)
    if len(name) > TOPIC_NAME_MAX_LENGTH:
        _fail(kind, name, f"must not be longer than {TOPIC_NAME_MAX_LENGTH} characters")
    return name


def validate_namespace(namespace: str) -> str:
    """Check a namespace and return its normal form.

    ``""`` becomes ``"/"``, a relative ``"robot1"`` becomes ``"/robot1"`` and one trailing
    ``/`` is dropped (``"/robot1/"`` -> ``"/robot1"``); everything else follows rmw's rules.
    """
    namespace = _require_str("namespace", namespace)
    normal = namespace if namespace.startswith("/") else "/" + namespace
    if len(normal) > 1 and normal.endswith("/") and not normal.endswith("//"):
        normal = normal[:-1]
    if normal == "/":
        return normal
    try:
        validate_full_name(normal, kind="namespace")
    except InvalidNameError as error:
        if normal == namespace:
            raise
        raise InvalidNameError(f"{error} (normalized from {namespace!r})") from None
    if len(normal) > NAMESPACE_MAX_LENGTH:
        _fail("namespace", normal, f"must not be longer than {NAMESPACE_MAX_LENGTH} characters")
    return normal


def validate_topic_name(name: str, *, kind: str = "topic name") -> str:
    """Check a topic name before expansion (rcl's rule); return it unchanged.

    Relative names, ``~`` (the node's private namespace, only as the first character and then
    followed by ``/``) and ``{substitutions}`` are allowed.
    """
    name = _require_str(kind, name)
    if _VALID_TOPIC.fullmatch(name):
        return name
    return _check_topic_name(name, kind)


def _check_topic_name(name: str, kind: str) -> str:
    if not name:
        _fail(kind, name, "must not be empty")
    if name[0].isdigit():
        _fail(kind, name, "a name token must not start with a number", 0)
    if name[-1] == "/":
        _fail(kind, name, "must not end with '/'", len(name) - 1)
    brace_at: int | None = None
    for index, char in enumerate(name):
        if _is_word_char(char):
            if brace_at is not None and index == brace_at + 1 and char.isdigit():
                _fail(kind, name, "a substitution must not start with a number", index)
        elif char in "/{}~":
            if char == "~" and index != 0:
                _fail(kind, name, "'~' is allowed only as the first character", index)
            if brace_at is not None and char != "}":
                _fail(kind, name, "a substitution may contain only letters, digits and '_'", index)
            if char == "{":
                brace_at = index
            elif char == "}":
                if brace_at is None:
                    _fail(kind, name, "unmatched '}'", index)
                if index == brace_at + 1:
                    _fail(kind, name, "empty substitution '{}'", index)
                brace_at = None
        else:
            if brace_at is not None:
                _fail(kind, name, "a substitution may contain only letters, digits and '_'", index)
            _fail(kind, name, "may contain only letters, digits, '_', '/', '~', '{' and '}'", index)
    if brace_at is not None:
        _fail(kind, name, "unmatched '{'", brace_at)
    for index in range(len(name) - 1):
        if name[index] == "/" and name[index + 1] == "/":
            _fail(kind, name, "must not contain repeated '/'", index + 1)
        if name[index] == "/" and name[index + 1].isdigit():
            _fail(kind, name, "a name token must not start with a number", index + 1)
    if name[0] == "~" and len(name) > 1 and name[1] != "/":
        _fail(kind, name, "'~' must be followed by '/' (write '~/name')", 1)
    return name


def validate_service_name(name: str) -> str:
    """Check a service name before expansion: the same rules as topic names."""
    return validate_topic_name(name, kind="service name")


def fully_qualified_node_name(name: str, namespace: str) -> str:
    """``/ns/name`` (``/name`` in the root namespace), both parts validated."""
    namespace = validate_namespace(namespace)
    validate_node_name(name)
    return namespace + name if namespace == "/" else f"{namespace}/{name}"


def expand_topic_name(
    name: str,
    node_name: str,
    namespace: str,
    *,
    substitutions: Mapping[str, str] | None = None,
    kind: str = "topic name",
) -> str:
    """Expand a topic or service name to its fully qualified form, as rcl does.

    Absolute names stay; ``~`` becomes the node's fully qualified name; ``{node}``,
    ``{ns}`` and ``{namespace}`` (and any extra ``substitutions``) are replaced; a name still
    relative then gets the namespace in front. The result is validated.
    """
    if substitutions is None and type(name) is type(node_name) is type(namespace) is str:
        return _expand_cached(name, node_name, namespace, kind)
    return _expand(name, node_name, namespace, substitutions, kind)


@functools.lru_cache(maxsize=4096)
def _expand_cached(name: str, node_name: str, namespace: str, kind: str) -> str:
    return _expand(name, node_name, namespace, None, kind)


def _expand(
    name: str,
    node_name: str,
    namespace: str,
    substitutions: Mapping[str, str] | None,
    kind: str,
) -> str:
    validate_topic_name(name, kind=kind)
    validate_node_name(node_name)
    namespace = validate_namespace(namespace)
    if name.startswith("/") and "{" not in name:
        return validate_full_name(name, kind=kind)
    expanded = name
    if expanded.startswith("~"):
        expanded = fully_qualified_node_name(node_name, namespace) + expanded[1:]
    if "{" in expanded:
        values = {"node": node_name, "ns": namespace, "namespace": namespace}
        if substitutions:
            values = {**substitutions, **values}

        def substitute(match: re.Match[str]) -> str:
            key = match.group(1)
            if key not in values:
                known = ", ".join("{" + k + "}" for k in values)
                raise InvalidNameError(
                    f"invalid {kind} {name!r}: unknown substitution {match.group(0)!r} "
                    f"(known: {known})"
                )
            return values[key]

        expanded = _SUBSTITUTION.sub(substitute, expanded)
    if not expanded.startswith("/"):
        expanded = (namespace if namespace == "/" else namespace + "/") + expanded
    try:
        return validate_full_name(expanded, kind=kind)
    except InvalidNameError as error:
        if expanded == name:
            raise
        raise InvalidNameError(f"{error} (expanded from {name!r})") from None


@dataclass(frozen=True, slots=True)
class RemapRule:
    """One remapping rule, ``[node:]match:=replacement``.

    ``node`` restricts the rule to nodes of that name. The special rules ``__ns:=/x`` and
    ``__node:=name`` (also written ``__name``) have ``match`` ``"__ns"`` / ``"__node"``.
    ``kind`` is ``"topic"`` or ``"service"`` for rules written with a ``rostopic://`` or
    ``rosservice://`` prefix, else ``"any"``.
    """

    match: str
    replacement: str
    node: str | None = None
    kind: RemapKind = "any"

    @property
    def is_node_name_rule(self) -> bool:
        """True for ``__node:=name``."""
        return self.match == _NODE_RULE

    @property
    def is_namespace_rule(self) -> bool:
        """True for ``__ns:=/namespace``."""
        return self.match == _NAMESPACE_RULE

    def applies_to(self, node_name: str) -> bool:
        """Whether this rule is meant for a node of that name."""
        return self.node is None or self.node == node_name

    def __str__(self) -> str:
        prefix = f"{self.node}:" if self.node else ""
        scheme = {"topic": "rostopic://", "service": "rosservice://"}.get(self.kind, "")
        return f"{prefix}{scheme}{self.match}:={self.replacement}"


def parse_remap(text: str) -> RemapRule:
    """Parse ``from:=to``, ``node:from:=to``, ``__ns:=/x`` or ``__node:=name``."""
    text = _require_str("remap rule", text)
    if ":=" not in text:
        raise InvalidNameError(f"invalid remap rule {text!r}: expected 'from:=to' (no ':=' found)")
    left, replacement = text.split(":=", 1)
    if ":=" in replacement:
        raise InvalidNameError(f"invalid remap rule {text!r}: more than one ':='")
    node: str | None = None
    colon = left.find(":")
    if colon >= 0 and not left.startswith("://", colon):
        node, left = left[:colon], left[colon + 1 :]
        try:
            validate_node_name(node)
        except InvalidNameError as error:
            raise InvalidNameError(f"invalid remap rule {text!r}: node prefix: {error}") from None
    kind: RemapKind = "any"
    for prefix, prefix_kind in _URL_PREFIXES.items():
        if left.startswith(prefix):
            left, kind = left[len(prefix) :], prefix_kind
    try:
        if left in (_NODE_RULE, "__name", _NAMESPACE_RULE):
            if kind != "any":
                raise InvalidNameError(f"{left} cannot have a rostopic:// or rosservice:// prefix")
            if left == _NAMESPACE_RULE:
                if not replacement.startswith("/"):
                    raise InvalidNameError(
                        f"the namespace {replacement!r} must be fully qualified (start with '/')"
                    )
                return RemapRule(_NAMESPACE_RULE, validate_namespace(replacement), node)
            return RemapRule(_NODE_RULE, validate_node_name(replacement), node)
        validate_topic_name(left, kind="name to match")
        validate_topic_name(replacement, kind="replacement name")
    except InvalidNameError as error:
        raise InvalidNameError(f"invalid remap rule {text!r}: {error}") from None
    return RemapRule(left, replacement, node, kind)


def apply_remaps(
    fq_name: str,
    rules: Iterable[RemapRule],
    node_name: str,
    namespace: str,
    *,
    kind: Literal["topic", "service"] = "topic",
) -> str:
    """Apply the first rule whose expanded match equals ``fq_name``; else return it unchanged.

    As in rcl, each rule's match and replacement are expanded relative to the node
    (``node_name``/``namespace``: the node's final, already remapped, name), rules whose match
    cannot be expanded are skipped, and only one rule is ever applied.
    """
    for rule in rules:
        if rule.is_node_name_rule or rule.is_namespace_rule:
            continue
        if rule.kind not in ("any", kind) or not rule.applies_to(node_name):
            continue
        try:
            expanded_match = expand_topic_name(rule.match, node_name, namespace)
        except InvalidNameError:
            continue
        if expanded_match == fq_name:
            return expand_topic_name(
                rule.replacement, node_name, namespace, kind=f"{kind} name (remapped by {rule})"
            )
    return fq_name


def resolve_name(
    name: str,
    node_name: str,
    namespace: str,
    rules: Iterable[RemapRule] = (),
    *,
    kind: Literal["topic", "service"] = "topic",
) -> str:
    """Expand ``name`` for the node, then apply the remapping ``rules``: the name on the wire."""
    expanded = expand_topic_name(name, node_name, namespace, kind=f"{kind} name")
    return apply_remaps(expanded, rules, node_name, namespace, kind=kind)


def remap_node_name(node_name: str, rules: Iterable[RemapRule]) -> str:
    """The node's name after the first matching ``__node:=`` rule."""
    validate_node_name(node_name)
    for rule in rules:
        if rule.is_node_name_rule and rule.applies_to(node_name):
            return rule.replacement
    return node_name


def remap_namespace(node_name: str, namespace: str, rules: Iterable[RemapRule]) -> str:
    """The node's namespace after the first matching ``__ns:=`` rule (normalized)."""
    for rule in rules:
        if rule.is_namespace_rule and rule.applies_to(node_name):
            return rule.replacement
    return validate_namespace(namespace)


def resolve_node(node_name: str, namespace: str, rules: Iterable[RemapRule]) -> tuple[str, str]:
    """The node's final ``(name, namespace)``: rcl remaps the name, then (matching rules
    against the new name) the namespace."""
    rules = tuple(rules)
    name = remap_node_name(node_name, rules)
    return name, remap_namespace(name, namespace, rules)


def hidden(name: str) -> bool:
    """Whether a node, topic or service name is hidden: one of its tokens starts with ``_``."""
    return any(token.startswith("_") for token in name.split("/"))
