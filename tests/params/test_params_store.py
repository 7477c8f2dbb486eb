"""ParameterStore: declare, get, set, validate, list, undeclare."""

from __future__ import annotations

import pytest

from aiorobo._errors import ParameterError
from aiorobo.params import (
    FloatingPointRange,
    IntegerRange,
    ParameterEvent,
    ParameterStore,
    ParameterType,
    SetResult,
)


@pytest.fixture
def store() -> ParameterStore:
    return ParameterStore("/robot1/talker")


def test_declare_returns_the_default_and_describes_it(store: ParameterStore) -> None:
    assert store.declare("rate", 10.0, description="Hz", additional_constraints="> 0") == 10.0
    descriptor = store.describe("rate")
    assert descriptor.name == "rate"
    assert descriptor.type is ParameterType.DOUBLE
    assert (descriptor.description, descriptor.additional_constraints) == ("Hz", "> 0")
    assert not descriptor.read_only and not descriptor.dynamic_typing
    assert store.get("rate") == 10.0
    assert store.type_of("rate") is ParameterType.DOUBLE
    assert store.has("rate") and "rate" in store and len(store) == 1


def test_override_wins_over_the_default_unless_ignored() -> None:
    store = ParameterStore("/n", {"rate": 20.0, "name": "from-cli"})
    assert store.declare("rate", 10.0) == 20.0
    assert store.declare("name", "default", ignore_override=True) == "default"
    assert store.overrides == {"rate": 20.0, "name": "from-cli"}


def test_override_gives_the_type_when_there_is_no_default() -> None:
    store = ParameterStore("/n", {"count": 3})
    assert store.declare("count") == 3
    assert store.type_of("count") is ParameterType.INTEGER


def test_an_int_override_widens_to_a_double_parameter() -> None:
    store = ParameterStore("/n", {"gain": 2, "gains": [1, 2]})
    assert store.declare("gain", 0.5) == 2.0
    assert isinstance(store.get("gain"), float)
    assert store.declare("gains", [0.5]) == [1.0, 2.0]


def test_override_of_the_wrong_type_is_an_error() -> None:
    store = ParameterStore("/n", {"rate": "fast"})
    with pytest.raises(ParameterError, match=r"the override 'fast' is STRING.*is DOUBLE"):
        store.declare("rate", 1.0)


def test_override_outside_the_range_is_an_error() -> None:
    store = ParameterStore("/n", {"level": 11})
    with pytest.raises(ParameterError, match=r"with the override: .*11 is outside the range"):
        store.declare("level", 5, range=(0, 10))


def test_declaring_twice_or_badly_raises(store: ParameterStore) -> None:
    store.declare("a", 1)
    with pytest.raises(ParameterError, match="already declared"):
        store.declare("a", 2)
    with pytest.raises(ParameterError, match="invalid parameter name 'b c'"):
        store.declare("b c", 1)
    with pytest.raises(ParameterError, match="no default, type or override"):
        store.declare("nothing")
    with pytest.raises(ParameterError, match="empty list has no element type"):
        store.declare("items", [])
    with pytest.raises(
        ParameterError, match=r"default 'x' is STRING, but the parameter is INTEGER"
    ):
        store.declare("typed", "x", type=ParameterType.INTEGER)
    with pytest.raises(ParameterError, match="is not a parameter value"):
        store.declare("bad", {"a": 1})
    assert store.names() == ["a"]


def test_typed_declaration_without_a_value(store: ParameterStore) -> None:
    assert store.declare("port", type=ParameterType.INTEGER) is None
    with pytest.raises(ParameterError, match=r"'port' \(INTEGER\) has no value"):
        store.get("port")
    assert store.get_or("port", 7) == 7
    assert store.type_of("port") is ParameterType.NOT_SET
    assert store.set("port", 8)
    assert store.get("port") == 8
    assert store.declare("ids", [], type=ParameterType.INTEGER_ARRAY) == []


def test_get_of_undeclared_raises_and_get_or_defaults(store: ParameterStore) -> None:
    with pytest.raises(ParameterError, match="'nope' is not declared on /robot1/talker"):
        store.get("nope")
    with pytest.raises(ParameterError, match="not declared"):
        store.describe("nope")
    assert store.get_or("nope", 5) == 5
    assert store.type_of("nope") is ParameterType.NOT_SET


def test_arrays_come_out_as_fresh_lists(store: ParameterStore) -> None:
    store.declare("ids", (1, 2))
    first = store.get("ids")
    assert first == [1, 2]
    assert isinstance(first, list)
    first.append(3)
    assert store.get("ids") == [1, 2]


def test_set_checks_type_readonly_range_and_declaration(store: ParameterStore) -> None:
    store.declare("speed", 1.0, range=FloatingPointRange(0.0, 5.0, 0.5))
    store.declare("mode", "auto", read_only=True)
    assert store.set("speed", 2.5) == SetResult(True, "")
    assert store.set("speed", 3) == SetResult(True, "")  # an int widens to DOUBLE
    assert store.get("speed") == 3.0
    assert not store.set("speed", 2.7)
    assert "outside the range [0, 5] step 0.5" in store.set("speed", 2.7).reason
    assert "cannot set a STRING value" in store.set("speed", "fast").reason
    assert "dynamic_typing=True" in store.set("speed", True).reason
    assert store.set("mode", "manual") == SetResult(False, "parameter 'mode' is read-only")
    assert store.set("other", 1) == SetResult(
        False, "parameter 'other' is not declared on /robot1/talker"
    )
    assert "not a parameter value" in store.set("speed", {"x": 1}).reason
    assert store.get("speed") == 3.0 and store.get("mode") == "auto"


def test_integer_ranges_apply_to_arrays_element_by_element(store: ParameterStore) -> None:
    store.declare("ids", [2], range=IntegerRange(0, 10, 2))
    assert not store.declare("even", 4, range=(0, 10, 2)) % 2  # type: ignore[arg-type, operator]
    assert store.set("ids", [0, 2, 10])
    result = store.set("ids", [0, 3])
    assert not result and "3 is outside the range [0, 10] step 2" in result.reason


def test_range_must_suit_the_type(store: ParameterStore) -> None:
    with pytest.raises(ParameterError, match="STRING cannot have range"):
        store.declare("name", "x", range=(0, 1))
    with pytest.raises(ParameterError, match="INTEGER cannot have range"):
        store.declare("n", 1, range=FloatingPointRange(0, 1))
    with pytest.raises(ParameterError, match="range must be IntegerRange"):
        store.declare("m", 1, range=[0, 1])  # type: ignore[arg-type]


def test_dynamic_typing_allows_type_changes_and_deletion(store: ParameterStore) -> None:
    assert store.declare("anything", dynamic_typing=True) is None
    assert store.get("anything") is None
    assert store.set("anything", 3)
    assert store.describe("anything").type is ParameterType.INTEGER
    assert store.set("anything", "three")
    assert store.type_of("anything") is ParameterType.STRING
    assert store.set("anything", None)  # NOT_SET deletes, as in rclpy
    assert not store.has("anything")


def test_allow_undeclared_declares_on_set() -> None:
    store = ParameterStore("/n", allow_undeclared=True)
    assert store.set("free", [1.5])
    assert store.get("free") == [1.5]
    assert store.describe("free").dynamic_typing
    assert not store.set("bad name", 1)
    assert not store.set("ghost", None)


def test_validators_see_the_change_and_can_reject_it(store: ParameterStore) -> None:
    seen: list[list[tuple[str, object]]] = []

    def only_even(pairs: list[tuple[str, object]]) -> str | None:
        seen.append(pairs)
        odd = [name for name, value in pairs if isinstance(value, int) and value % 2]
        return f"{', '.join(odd)} must be even" if odd else None

    remove = store.add_validator(only_even)
    assert store.declare("n", 2) == 2
    with pytest.raises(ParameterError, match="n2 must be even"):
        store.declare("n2", 3)
    assert store.set("n", 3) == SetResult(False, "n must be even")
    assert store.set("n", 4)
    assert seen[-1] == [("n", 4)]
    remove()
    assert store.set("n", 5)


def test_a_validator_that_raises_rejects_with_its_error(store: ParameterStore) -> None:
    store.declare("x", 1)

    def broken(pairs: list[tuple[str, object]]) -> str | None:
        raise RuntimeError("boom")

    store.add_validator(broken)
    result = store.set("x", 2)
    assert not result and "raised RuntimeError: boom" in result.reason
    store.remove_validator(broken)
    store.remove_validator(broken)  # removing twice is harmless
    assert store.set("x", 2)


def test_set_many_one_by_one_and_atomically(store: ParameterStore) -> None:
    store.declare("a", 1)
    store.declare("b", 1, range=(0, 5))
    assert store.set_many({"a": 2, "b": 9}) == [
        SetResult(True, ""),
        SetResult(False, "parameter 'b': 9 is outside the range [0, 5]"),
    ]
    assert (store.get("a"), store.get("b")) == (2, 1)
    result = store.set_many({"a": 3, "b": 9}, atomic=True)
    assert not result and "outside the range" in result.reason
    assert (store.get("a"), store.get("b")) == (2, 1)  # all or nothing
    assert store.set_many({"a": 3, "b": 4}, atomic=True)
    assert (store.get("a"), store.get("b")) == (3, 4)


def test_atomic_validators_see_every_change_at_once(store: ParameterStore) -> None:
    store.declare("lo", 0)
    store.declare("hi", 10)

    def ordered(pairs: list[tuple[str, object]]) -> str | None:
        values = {"lo": store.get("lo"), "hi": store.get("hi"), **dict(pairs)}
        return None if values["lo"] <= values["hi"] else "lo must not exceed hi"  # type: ignore[operator]

    store.add_validator(ordered)
    assert not store.set("lo", 20)
    assert store.set_many({"hi": 30, "lo": 20}, atomic=True)
    assert store.set_many({"hi": 1, "lo": 2}, atomic=True).reason == "lo must not exceed hi"


def test_undeclare(store: ParameterStore) -> None:
    store.declare("a", 1)
    store.declare("fixed", 1, read_only=True)
    store.undeclare("a")
    assert not store.has("a")
    with pytest.raises(ParameterError, match="not declared"):
        store.undeclare("a")
    with pytest.raises(ParameterError, match="read-only"):
        store.undeclare("fixed")


NAMES = ["a", "a.b", "a.b.c", "a.b.c.d", "ab", "x.y", "x.y.z"]


@pytest.mark.parametrize(
    ("prefixes", "depth", "names", "found_prefixes"),
    [
        ((), 0, NAMES, ["a", "a.b", "a.b.c", "x", "x.y"]),
        ((), 1, ["a", "ab"], []),
        ((), 2, ["a", "a.b", "ab", "x.y"], ["a", "x"]),
        (("a",), 0, ["a", "a.b", "a.b.c", "a.b.c.d"], ["a", "a.b", "a.b.c"]),
        (("a",), 1, ["a", "a.b"], ["a"]),
        (("a",), 2, ["a", "a.b", "a.b.c"], ["a", "a.b"]),
        (("a.b", "x"), 1, ["a.b", "a.b.c", "x.y"], ["a", "a.b", "x"]),
        (("nope",), 0, [], []),
    ],
)
def test_list_parameters_has_list_parameters_semantics(
    prefixes: tuple[str, ...], depth: int, names: list[str], found_prefixes: list[str]
) -> None:
    store = ParameterStore("/n")
    for name in reversed(NAMES):
        store.declare(name, 0)
    listing = store.list_parameters(prefixes, depth)
    assert list(listing.names) == names
    assert sorted(listing.prefixes) == sorted(found_prefixes)
    assert store.names(prefixes, depth) == names


def test_declare_overrides_and_as_dict() -> None:
    store = ParameterStore("/n", {"a": 1, "b": [True]})
    store.declare("a", 0)
    assert store.declare_overrides() == ["b"]
    assert store.as_dict() == {"a": 1, "b": [True]}


def test_subscribe_hook_sees_new_changed_and_deleted(store: ParameterStore) -> None:
    events: list[ParameterEvent] = []
    unsubscribe = store.subscribe(events.append)
    store.declare("a", 1)
    store.set("a", 2)
    store.set("a", "bad")  # rejected: no event
    store.set_many({"a": 3, "b": 1}, atomic=True)  # rejected ('b' undeclared): no event
    store.undeclare("a")
    unsubscribe()
    store.declare("c", 1)
    assert events == [
        ParameterEvent(new=(("a", 1),), node="/robot1/talker"),
        ParameterEvent(changed=(("a", 2),), node="/robot1/talker"),
        ParameterEvent(deleted=("a",), node="/robot1/talker"),
    ]


def test_a_failing_hook_is_logged_and_does_not_stop_the_change(
    store: ParameterStore, caplog: pytest.LogCaptureFixture
) -> None:
    def broken(event: ParameterEvent) -> None:
        raise ValueError("hook failed")

    seen: list[ParameterEvent] = []
    store.subscribe(broken)
    store.subscribe(seen.append)
    store.declare("a", 1)
    assert store.get("a") == 1 and len(seen) == 1
    assert "parameter event callback" in caplog.text
