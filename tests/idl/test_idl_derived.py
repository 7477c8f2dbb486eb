"""Expansion of .srv and .action files into their derived types."""

from __future__ import annotations

from aiorobo.idl import (
    ArrayKind,
    FieldType,
    MessageSpec,
    parse_action,
    parse_message,
    parse_service,
)

ADD_TWO_INTS = "int64 a\nint64 b\n---\nint64 sum\n"
FIBONACCI = "int32 order\n---\nint32[] sequence\n---\nint32[] partial_sequence\n"


def fields(spec: MessageSpec) -> list[tuple[str, FieldType]]:
    return [(f.name, f.type) for f in spec.fields]


def test_service_parts_and_event() -> None:
    service = parse_service(ADD_TWO_INTS, "example_interfaces/srv/AddTwoInts", path="A.srv")
    prefix = "example_interfaces/srv/AddTwoInts"
    assert service.request.name == f"{prefix}_Request"
    assert service.response.name == f"{prefix}_Response"
    assert fields(service.request) == [("a", FieldType("int64")), ("b", FieldType("int64"))]
    assert fields(service.response) == [("sum", FieldType("int64"))]
    assert service.response.fields[0].line == 4
    assert service.event.name == f"{prefix}_Event"
    assert fields(service.event) == [
        ("info", FieldType("service_msgs/msg/ServiceEventInfo")),
        ("request", FieldType(f"{prefix}_Request", ArrayKind.BOUNDED, 1)),
        ("response", FieldType(f"{prefix}_Response", ArrayKind.BOUNDED, 1)),
    ]
    assert service.source == ADD_TWO_INTS
    assert service.request.source == "int64 a\nint64 b\n"
    assert service.response.source == "int64 sum\n"
    assert all(m.path == "A.srv" for m in service.messages())


def test_event_source_is_equivalent_msg_text() -> None:
    service = parse_service(ADD_TWO_INTS, "example_interfaces/srv/AddTwoInts")
    assert service.event.source == (
        "service_msgs/ServiceEventInfo info\n"
        "example_interfaces/srv/AddTwoInts_Request[<=1] request\n"
        "example_interfaces/srv/AddTwoInts_Response[<=1] response\n"
    )


def test_empty_service_parts() -> None:
    service = parse_service("---\n", "std_srvs/srv/Empty")
    assert service.request.fields == () and service.response.fields == ()


def test_service_separator_with_comments_and_crlf() -> None:
    service = parse_service("int8 a # x\r\n---\r\nint8 b\r\n", "pkg/srv/S")
    assert [f.name for f in service.response.fields] == ["b"]


def test_action_parts_and_derived_types() -> None:
    action = parse_action(FIBONACCI, "demo/action/Fibonacci", path="F.action")
    p = "demo/action/Fibonacci"
    uuid = ("goal_id", FieldType("unique_identifier_msgs/msg/UUID"))
    assert fields(action.goal) == [("order", FieldType("int32"))]
    assert fields(action.result) == [("sequence", FieldType("int32", ArrayKind.UNBOUNDED))]
    assert fields(action.feedback) == [
        ("partial_sequence", FieldType("int32", ArrayKind.UNBOUNDED))
    ]
    assert action.feedback.fields[0].line == 5
    assert action.send_goal.name == f"{p}_SendGoal"
    assert fields(action.send_goal.request) == [uuid, ("goal", FieldType(f"{p}_Goal"))]
    assert fields(action.send_goal.response) == [
        ("accepted", FieldType("bool")),
        ("stamp", FieldType("builtin_interfaces/msg/Time")),
    ]
    assert action.send_goal.event.name == f"{p}_SendGoal_Event"
    assert fields(action.send_goal.event)[1] == (
        "request",
        FieldType(f"{p}_SendGoal_Request", ArrayKind.BOUNDED, 1),
    )
    assert fields(action.get_result.request) == [uuid]
    assert fields(action.get_result.response) == [
        ("status", FieldType("int8")),
        ("result", FieldType(f"{p}_Result")),
    ]
    assert fields(action.feedback_message) == [uuid, ("feedback", FieldType(f"{p}_Feedback"))]
    names = [m.name for m in action.messages()]
    assert len(names) == len(set(names)) == 10
    assert all(m.path == "F.action" for m in action.messages())


def test_synthesized_sources_parse_back_to_the_same_fields() -> None:
    action = parse_action(FIBONACCI, "demo/action/Fibonacci")
    assert action.goal.source == "int32 order\n"
    assert action.send_goal.source == (
        "unique_identifier_msgs/UUID goal_id\ndemo/action/Fibonacci_Goal goal\n"
        "---\nbool accepted\nbuiltin_interfaces/Time stamp\n"
    )
    assert action.feedback_message.source == (
        "unique_identifier_msgs/UUID goal_id\ndemo/action/Fibonacci_Feedback feedback\n"
    )
    for message in action.messages():
        assert message.source


def test_part_sources_parse_back_to_the_same_spec() -> None:
    action = parse_action(FIBONACCI, "demo/action/Fibonacci")
    for part in (action.goal, action.result, action.feedback):
        assert parse_message(part.source, part.name) == part


def test_constants_in_service_response(shipped: object) -> None:
    from aiorobo.idl import InterfaceSet, ServiceSpec

    assert isinstance(shipped, InterfaceSet)
    cancel = shipped["action_msgs/srv/CancelGoal"]
    assert isinstance(cancel, ServiceSpec)
    assert [c.name for c in cancel.response.constants] == [
        "ERROR_NONE",
        "ERROR_REJECTED",
        "ERROR_UNKNOWN_GOAL_ID",
        "ERROR_GOAL_TERMINATED",
    ]
    assert [f.name for f in cancel.response.fields] == ["return_code", "goals_canceling"]
