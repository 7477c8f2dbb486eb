"""Property tests: expansion of generated valid names is consistent with its definition."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from aiorobo.names import (
    expand_topic_name,
    fully_qualified_node_name,
    hidden,
    parse_remap,
    resolve_name,
    validate_full_name,
    validate_namespace,
)

tokens = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,8}", fullmatch=True)
paths = st.lists(tokens, min_size=1, max_size=4).map("/".join)
namespaces = st.lists(tokens, max_size=3).map(lambda parts: "/" + "/".join(parts))


@given(name=paths, node=tokens, namespace=namespaces)
def test_relative_private_and_absolute_expansion(name: str, node: str, namespace: str) -> None:
    base = "" if namespace == "/" else namespace
    fqn = fully_qualified_node_name(node, namespace)
    assert validate_namespace(namespace) == namespace
    assert expand_topic_name(name, node, namespace) == f"{base}/{name}"
    assert expand_topic_name("~/" + name, node, namespace) == f"{fqn}/{name}"
    assert expand_topic_name("/" + name, node, namespace) == "/" + name
    assert expand_topic_name("{node}/" + name, node, namespace) == f"{base}/{node}/{name}"
    assert validate_full_name(expand_topic_name(name, node, namespace))


@given(name=paths, target=paths, node=tokens, namespace=namespaces)
def test_a_rule_written_relative_matches_its_expansion(
    name: str, target: str, node: str, namespace: str
) -> None:
    rules = [parse_remap(f"{name}:={target}")]
    expected = expand_topic_name(target, node, namespace)
    assert resolve_name(name, node, namespace, rules) == expected
    assert resolve_name(expand_topic_name(name, node, namespace), node, namespace, rules) == (
        expected
    )


@given(name=paths)
def test_hidden_iff_a_token_starts_with_underscore(name: str) -> None:
    assert hidden("/" + name) == any(token.startswith("_") for token in name.split("/"))


name_soup = st.text(alphabet="ab1_/~{}-", max_size=12)


@given(text=name_soup)
def test_fast_paths_accept_only_what_the_full_checks_accept(text: str) -> None:
    from aiorobo import names

    for fast, check in (
        (names._VALID_TOPIC, lambda t: names._check_topic_name(t, "topic name")),
        (names._VALID_FULL, lambda t: names._check_full_name(t, "topic name")),
        (names._VALID_NODE, names._check_node_name),
    ):
        try:
            check(text)
            accepted = True
        except names.InvalidNameError:  # type: ignore[attr-defined]
            accepted = False
        if fast.fullmatch(text):
            assert accepted, text
