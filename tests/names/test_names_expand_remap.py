"""Name expansion and remapping, with rcl's test vectors."""

from __future__ import annotations

import pytest

from aiorobo._errors import InvalidNameError
from aiorobo.names import (
    RemapRule,
    apply_remaps,
    expand_topic_name,
    parse_remap,
    remap_namespace,
    remap_node_name,
    resolve_name,
    resolve_node,
)


@pytest.mark.parametrize(
    ("name", "node", "namespace", "expected"),
    [
        ("/foo", "my_node", "/my_ns", "/foo"),
        ("foo", "my_node", "/my_ns", "/my_ns/foo"),
        ("~", "my_node", "/my_ns", "/my_ns/my_node"),
        ("~/foo", "my_node", "/my_ns", "/my_ns/my_node/foo"),
        ("{node}", "my_node", "/my_ns", "/my_ns/my_node"),
        ("{ns}", "my_node", "/my_ns", "/my_ns"),
        ("{namespace}", "my_node", "/my_ns", "/my_ns"),
        ("{node}/chatter", "my_node", "/my_ns", "/my_ns/my_node/chatter"),
        ("{ns}/chatter", "my_node", "/my_ns", "/my_ns/chatter"),
        ("{ns}/{node}/chatter", "my_node", "/my_ns", "/my_ns/my_node/chatter"),
        ("/{node}", "my_node", "/my_ns", "/my_node"),
        ("~/{node}", "my_node", "/my_ns", "/my_ns/my_node/my_node"),
        ("foo/{node}/{node}", "n", "/ns", "/ns/foo/n/n"),
        ("foo", "my_node", "/", "/foo"),
        ("~", "my_node", "/", "/my_node"),
        ("~/foo", "my_node", "/", "/my_node/foo"),
        ("{node}", "my_node", "/", "/my_node"),
        ("foo/bar", "n", "/a/b", "/a/b/foo/bar"),
        ("chatter", "talker", "robot1", "/robot1/chatter"),
        ("chatter", "talker", "", "/chatter"),
    ],
)
def test_expand_topic_name(name: str, node: str, namespace: str, expected: str) -> None:
    assert expand_topic_name(name, node, namespace) == expected


def test_expansion_rejects_unknown_substitutions_and_names_them() -> None:
    with pytest.raises(InvalidNameError, match=r"unknown substitution '\{bar\}'"):
        expand_topic_name("foo/{bar}", "n", "/ns")


def test_expansion_accepts_extra_substitutions_but_builtins_win() -> None:
    extra = {"robot": "r2", "node": "ignored"}
    assert expand_topic_name("{robot}/{node}", "n", "/ns", substitutions=extra) == "/ns/r2/n"


def test_expansion_validates_the_result() -> None:
    # rcl produces '//foo' here; rmw then rejects it: we reject it at once.
    with pytest.raises(InvalidNameError, match=r"repeated '/'.*expanded from '\{ns\}/foo'"):
        expand_topic_name("{ns}/foo", "n", "/")


def test_expansion_validates_its_inputs() -> None:
    with pytest.raises(InvalidNameError, match="topic name"):
        expand_topic_name("foo//bar", "n", "/ns")
    with pytest.raises(InvalidNameError, match="node name"):
        expand_topic_name("foo", "1n", "/ns")
    with pytest.raises(InvalidNameError, match="namespace"):
        expand_topic_name("foo", "n", "/n s")


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ("foo:=bar", RemapRule("foo", "bar")),
        ("/foo:=/bar", RemapRule("/foo", "/bar")),
        ("~/foo:=bar", RemapRule("~/foo", "bar")),
        ("talker:foo:=bar", RemapRule("foo", "bar", node="talker")),
        ("__ns:=/x", RemapRule("__ns", "/x")),
        ("__ns:=/x/", RemapRule("__ns", "/x")),
        ("__node:=new", RemapRule("__node", "new")),
        ("__name:=new", RemapRule("__node", "new")),
        ("talker:__ns:=/robot1", RemapRule("__ns", "/robot1", node="talker")),
        ("rostopic://foo:=bar", RemapRule("foo", "bar", kind="topic")),
        ("talker:rosservice://srv:=/s", RemapRule("srv", "/s", node="talker", kind="service")),
        ("__private:=x", RemapRule("__private", "x")),
    ],
)
def test_parse_remap(text: str, rule: RemapRule) -> None:
    assert parse_remap(text) == rule
    assert parse_remap(str(rule)) == rule


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("foo", "no ':=' found"),
        ("foo:=", "replacement name"),
        (":=bar", "name to match"),
        ("1foo:=bar", "must not start with a number"),
        ("foo:=bar:=baz", "more than one ':='"),
        ("bad-node:foo:=bar", "node prefix"),
        ("__ns:=x", "must be fully qualified"),
        ("__ns:=/1x", "namespace"),
        ("__node:=1x", "must not start with a number"),
        ("__node:=a/b", "node name"),
        ("rostopic://__ns:=/x", "prefix"),
        ("foo:=bar baz", "' ' at index 3"),
    ],
)
def test_parse_remap_rejects_bad_rules(text: str, fragment: str) -> None:
    with pytest.raises(InvalidNameError, match="invalid remap rule") as caught:
        parse_remap(text)
    assert fragment in str(caught.value)


def _rules(*texts: str) -> list[RemapRule]:
    return [parse_remap(text) for text in texts]


@pytest.mark.parametrize(
    ("rules", "name", "expected"),
    [
        (("foo:=bar",), "foo", "/my_ns/bar"),
        (("foo:=bar",), "/my_ns/foo", "/my_ns/bar"),  # the match is expanded for the node
        (("foo:=bar",), "/foo", "/foo"),
        (("/foo:=/bar",), "/foo", "/bar"),
        (("~/foo:=bar",), "~/foo", "/my_ns/bar"),
        (("foo:=~/bar",), "foo", "/my_ns/my_node/bar"),
        (("foo:={node}/x",), "foo", "/my_ns/my_node/x"),
        (("my_node:foo:=bar",), "foo", "/my_ns/bar"),
        (("other:foo:=bar",), "foo", "/my_ns/foo"),
        (("foo:=a", "foo:=b"), "foo", "/my_ns/a"),  # the first matching rule wins
        (("foo:=bar", "bar:=baz"), "foo", "/my_ns/bar"),  # rules do not chain
        (("{nope}:=x", "foo:=y"), "foo", "/my_ns/y"),  # a match that cannot expand is skipped
        (("__ns:=/other", "__node:=x"), "foo", "/my_ns/foo"),  # special rules are skipped
        (("rosservice://foo:=bar",), "foo", "/my_ns/foo"),
        (("rostopic://foo:=bar",), "foo", "/my_ns/bar"),
    ],
)
def test_resolve_topic_names(rules: tuple[str, ...], name: str, expected: str) -> None:
    assert resolve_name(name, "my_node", "/my_ns", _rules(*rules)) == expected


def test_service_rules_apply_to_services_only() -> None:
    rules = _rules("rosservice://add:=sum", "rostopic://add:=topic_add")
    assert resolve_name("add", "n", "/", rules, kind="service") == "/sum"
    assert resolve_name("add", "n", "/", rules, kind="topic") == "/topic_add"


def test_apply_remaps_takes_an_expanded_name() -> None:
    rules = _rules("chatter:=/talk")
    assert apply_remaps("/robot1/chatter", rules, "talker", "/robot1") == "/talk"
    assert apply_remaps("/chatter", rules, "talker", "/robot1") == "/chatter"


def test_remapped_to_an_invalid_name_raises() -> None:
    rules = [RemapRule("foo", "{unknown}")]
    with pytest.raises(InvalidNameError, match="remapped by foo:=\\{unknown\\}"):
        resolve_name("foo", "n", "/", rules)


def test_node_name_and_namespace_remaps() -> None:
    rules = _rules("talker:__node:=speaker", "speaker:__ns:=/robot2", "listener:__ns:=/x")
    assert remap_node_name("talker", rules) == "speaker"
    assert remap_node_name("listener", rules) == "listener"
    # the namespace rule is matched against the already remapped name, as in rcl_node_init
    assert resolve_node("talker", "/robot1", rules) == ("speaker", "/robot2")
    assert resolve_node("listener", "", rules) == ("listener", "/x")
    assert resolve_node("other", "robot1/", rules) == ("other", "/robot1")
    assert remap_namespace("n", "", _rules("__ns:=/a", "__ns:=/b")) == "/a"


def test_expansion_reports_non_string_inputs_clearly() -> None:
    with pytest.raises(InvalidNameError, match="must be a str, not list"):
        expand_topic_name(["x"], "n", "/")  # type: ignore[arg-type]
    with pytest.raises(InvalidNameError, match="must be a str, not int"):
        expand_topic_name("x", 5, "/")  # type: ignore[arg-type]
