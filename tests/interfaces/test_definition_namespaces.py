"""interface_from_definition for srv/action namespace types (what Jazzy bags carry), the
codegen's top-level specs, and uint64 lists on both sides of 2**63."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import aiorobo
from aiorobo import idl
from aiorobo.codegen import top_level_specs
from interfaces.composition_interfaces.srv import ListNodes
from interfaces.example_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts

DERIVED: list[Any] = [
    AddTwoInts.Request,
    AddTwoInts.Response,
    AddTwoInts.Event,
    Fibonacci.Goal,
    Fibonacci.FeedbackMessage,
    Fibonacci.SendGoal.Request,
    Fibonacci.SendGoal.Event,
    Fibonacci.GetResult.Response,
]


@pytest.mark.parametrize("cls", DERIVED, ids=lambda c: c.__ros_type__)
def test_own_message_definition_gives_back_the_class(cls: Any) -> None:
    name = aiorobo.type_name(cls)
    assert aiorobo.interface_from_definition(name, aiorobo.message_definition(cls)) is cls


@pytest.mark.parametrize("cls", DERIVED, ids=lambda c: c.__ros_type__)
def test_a_changed_definition_builds_a_new_class(cls: Any) -> None:
    name = aiorobo.type_name(cls)
    text = aiorobo.message_definition(cls)
    first = text.split("\n", 1)[0]
    changed = text.replace(first, f"{first}\nint8 added", 1)
    new = aiorobo.interface_from_definition(name, changed)
    assert new is not cls and aiorobo.type_name(new) == name
    assert aiorobo.type_hash(new) != aiorobo.type_hash(cls)
    msg = new(added=-3)
    assert aiorobo.deserialize(aiorobo.serialize(msg), new) == msg


def test_service_event_from_a_bag_decodes_bytes_of_the_real_type() -> None:
    event = AddTwoInts.Event(request=[AddTwoInts.Request(a=2, b=3)])
    event.info.sequence_number = 9
    data = aiorobo.serialize(event)
    text = aiorobo.message_definition(AddTwoInts.Event).replace("int64 a", "int64 a  # a comment")
    rebuilt = aiorobo.interface_from_definition("example_interfaces/srv/AddTwoInts_Event", text)
    decoded = aiorobo.deserialize(data, rebuilt)
    assert decoded.request[0].b == 3 and decoded.info.sequence_number == 9


def test_top_level_specs_keeps_derived_types_given_alone() -> None:
    specs = idl.parse_definition(
        "example_interfaces/srv/AddTwoInts_Event", aiorobo.message_definition(AddTwoInts.Event)
    )
    names = [s.name for s in top_level_specs(specs)]
    assert "example_interfaces/srv/AddTwoInts_Event" in names
    assert "example_interfaces/srv/AddTwoInts_Request" in names
    service = AddTwoInts.__ros_spec__
    with_parent = {service.name: service, **{m.name: m for m in service.messages()}}
    assert [s.name for s in top_level_specs(with_parent)] == [service.name]  # type: ignore[arg-type]


def test_uint64_list_on_both_sides_of_2_63() -> None:
    values = [0, 1, 2**63 - 1, 2**63, 2**64 - 1]
    response = ListNodes.Response(full_node_names=list("abcde"), unique_ids=values)
    assert response.unique_ids.dtype == np.uint64
    assert [int(v) for v in response.unique_ids] == values
    decoded = aiorobo.deserialize(aiorobo.serialize(response), ListNodes.Response)
    assert [int(v) for v in decoded.unique_ids] == values


@pytest.mark.parametrize("bad", [[1, 2**64], [-1, 2**63], [0.5, 2**63], ["1", 2**63]])
def test_uint64_list_still_refuses_what_does_not_fit(bad: list[Any]) -> None:
    with pytest.raises(ValueError, match="unique_ids"):
        ListNodes.Response(unique_ids=bad)
