"""Node, namespace, topic and service name validation (rmw's and rcl's rules)."""

from __future__ import annotations

import pytest

from aiorobo._errors import InvalidNameError
from aiorobo.names import (
    NAMESPACE_MAX_LENGTH,
    NODE_NAME_MAX_LENGTH,
    TOPIC_NAME_MAX_LENGTH,
    fully_qualified_node_name,
    hidden,
    validate_full_name,
    validate_namespace,
    validate_node_name,
    validate_service_name,
    validate_topic_name,
)


@pytest.mark.parametrize("name", ["my_node", "_hidden", "N1", "a", "talker_2", "x" * 255])
def test_valid_node_names_are_returned_unchanged(name: str) -> None:
    assert validate_node_name(name) == name


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("", "must not be empty"),
        ("1node", "must not start with a number"),
        ("my-node", "'-' at index 2"),
        ("my node", "' ' at index 2"),
        ("ns/node", "give the namespace separately"),
        ("nöde", "'ö' at index 1"),
        ("~node", "'~' at index 0"),
        ("x" * 256, f"longer than {NODE_NAME_MAX_LENGTH}"),
    ],
)
def test_invalid_node_names_say_why(name: str, fragment: str) -> None:
    with pytest.raises(InvalidNameError, match="invalid node name") as caught:
        validate_node_name(name)
    assert fragment in str(caught.value)


def test_non_string_names_are_rejected() -> None:
    with pytest.raises(InvalidNameError, match="must be a str"):
        validate_node_name(3)  # type: ignore[arg-type]
    with pytest.raises(InvalidNameError, match="must be a str"):
        validate_topic_name(None)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("namespace", "normal"),
    [
        ("", "/"),
        ("/", "/"),
        ("robot1", "/robot1"),
        ("/robot1", "/robot1"),
        ("/robot1/", "/robot1"),
        ("robot1/", "/robot1"),
        ("/a/b_c/d2", "/a/b_c/d2"),
        ("/_private", "/_private"),
    ],
)
def test_namespaces_are_normalized(namespace: str, normal: str) -> None:
    assert validate_namespace(namespace) == normal


@pytest.mark.parametrize(
    ("namespace", "fragment"),
    [
        ("//", "must not end with '/'"),
        ("/a//b", "repeated '/'"),
        ("/a/", ""),  # trailing slash is stripped: valid, checked below
        ("/1a", "must not start with a number"),
        ("/a/2b", "'2' at index 3"),
        ("/a b", "' ' at index 2"),
        ("~", "'~' at index 1"),
        ("/a/{ns}", "'{' at index 3"),
        ("/a//", "must not end with '/'"),
    ],
)
def test_invalid_namespaces_say_why(namespace: str, fragment: str) -> None:
    if namespace == "/a/":
        assert validate_namespace(namespace) == "/a"
        return
    with pytest.raises(InvalidNameError, match="invalid namespace") as caught:
        validate_namespace(namespace)
    assert fragment in str(caught.value)


def test_namespace_length_limit_is_rmws() -> None:
    assert NAMESPACE_MAX_LENGTH == 245
    fits = "/" + "a" * (NAMESPACE_MAX_LENGTH - 1)
    assert validate_namespace(fits) == fits
    with pytest.raises(InvalidNameError, match="longer than 245"):
        validate_namespace(fits + "a")


@pytest.mark.parametrize(
    "name",
    ["foo", "/foo", "~", "~/foo", "{node}", "foo/{ns}/bar", "_foo", "foo_bar", "abc123", "a/b/c"],
)
def test_valid_topic_names(name: str) -> None:
    assert validate_topic_name(name) == name
    assert validate_service_name(name) == name


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("", "must not be empty"),
        ("/foo/", "must not end with '/'"),
        ("/", "must not end with '/'"),
        ("foo//bar", "'foo//bar' (character '/' at index 4): must not contain repeated '/'"),
        ("1foo", "must not start with a number"),
        ("foo/1bar", "'1' at index 4"),
        ("foo bar", "' ' at index 3"),
        ("foo-bar", "'-' at index 3"),
        ("~foo", "'~' must be followed by '/'"),
        ("foo/~bar", "'~' is allowed only as the first character"),
        ("foo/{bar", "unmatched '{'"),
        ("foo/bar}", "unmatched '}'"),
        ("{4foo}", "substitution must not start with a number"),
        ("{foo/bar}", "substitution may contain only"),
        ("foo/{{bar}_baz}", "substitution may contain only"),
        ("foo/{}", "empty substitution"),
        ("foo:bar", "':' at index 3"),
    ],
)
def test_invalid_topic_names_say_why(name: str, fragment: str) -> None:
    with pytest.raises(InvalidNameError, match="invalid topic name") as caught:
        validate_topic_name(name)
    assert fragment in str(caught.value)


def test_service_names_report_their_kind() -> None:
    with pytest.raises(InvalidNameError, match="invalid service name 'a b'"):
        validate_service_name("a b")


@pytest.mark.parametrize("name", ["/foo", "/foo/bar", "/_x/y_1", "/a"])
def test_valid_full_names(name: str) -> None:
    assert validate_full_name(name) == name


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("foo", "must be absolute"),
        ("~/foo", "must be absolute"),
        ("/foo/", "must not end with '/'"),
        ("/foo//bar", "repeated '/'"),
        ("/foo/1bar", "token must not start with a number"),
        ("/foo/{node}", "'{' at index 5"),
        ("/" + "a" * TOPIC_NAME_MAX_LENGTH, f"longer than {TOPIC_NAME_MAX_LENGTH}"),
    ],
)
def test_invalid_full_names(name: str, fragment: str) -> None:
    with pytest.raises(InvalidNameError) as caught:
        validate_full_name(name)
    assert fragment in str(caught.value)


def test_topic_length_limit_is_rmws() -> None:
    assert TOPIC_NAME_MAX_LENGTH == 247
    name = "/" + "a" * (TOPIC_NAME_MAX_LENGTH - 1)
    assert validate_full_name(name) == name


@pytest.mark.parametrize(
    ("name", "namespace", "fqn"),
    [("talker", "/robot1", "/robot1/talker"), ("talker", "/", "/talker"), ("n", "", "/n")],
)
def test_fully_qualified_node_name(name: str, namespace: str, fqn: str) -> None:
    assert fully_qualified_node_name(name, namespace) == fqn


def test_fully_qualified_node_name_validates_both_parts() -> None:
    with pytest.raises(InvalidNameError, match="node name"):
        fully_qualified_node_name("bad name", "/ns")
    with pytest.raises(InvalidNameError, match="namespace"):
        fully_qualified_node_name("ok", "/bad ns")


@pytest.mark.parametrize(
    ("name", "is_hidden"),
    [
        ("/_foo/bar", True),
        ("/foo/_bar", True),
        ("_node", True),
        ("/foo", False),
        ("/foo_/bar", False),
        ("/parameter_events", False),
    ],
)
def test_hidden_names(name: str, is_hidden: bool) -> None:
    assert hidden(name) is is_hidden
