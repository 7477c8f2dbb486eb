"""Concatenated ros2msg definitions (rosbag2/MCAP schemas): writing and parsing."""

from __future__ import annotations

import pytest

from aiorobo import InterfaceError
from aiorobo.idl import (
    InterfaceSet,
    MessageSpec,
    concatenate_definition,
    parse_definition,
    parse_message,
)

BAR = "=" * 80


def test_header_definition_exactly(shipped: InterfaceSet) -> None:
    assert concatenate_definition("std_msgs/msg/Header", shipped) == (
        "builtin_interfaces/Time stamp\nstring frame_id\n"
        f"\n{BAR}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    )


def test_dependencies_depth_first_in_name_order(shipped: InterfaceSet) -> None:
    text = concatenate_definition("visualization_msgs/msg/MarkerArray", shipped)
    shown = [line[5:] for line in text.splitlines() if line.startswith("MSG: ")]
    assert shown == [
        "visualization_msgs/Marker",
        "builtin_interfaces/Duration",
        "geometry_msgs/Point",
        "geometry_msgs/Pose",
        "geometry_msgs/Quaternion",
        "geometry_msgs/Vector3",
        "sensor_msgs/CompressedImage",
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "std_msgs/ColorRGBA",
        "visualization_msgs/MeshFile",
        "visualization_msgs/UVCoordinate",
    ]
    assert text.count(BAR) == len(shown)
    assert f"\n\n{BAR}\nMSG: " in text  # rosbag2's blank line before every delimiter


def test_every_shipped_message_round_trips(shipped: InterfaceSet) -> None:
    for spec in shipped.messages():
        text = concatenate_definition(spec.name, shipped)
        parsed = parse_definition(spec.name, text)
        assert next(iter(parsed)) == spec.name
        for name, part in parsed.items():
            assert part == shipped[name], name
        assert concatenate_definition(spec.name, parsed) == text


def test_service_event_definition(shipped: InterfaceSet) -> None:
    name = "example_interfaces/srv/AddTwoInts_Event"
    text = concatenate_definition(name, shipped)
    assert text.startswith(
        "service_msgs/ServiceEventInfo info\n"
        "example_interfaces/srv/AddTwoInts_Request[<=1] request\n"
    )
    assert "MSG: example_interfaces/srv/AddTwoInts_Request\nint64 a\nint64 b\n" in text
    parsed = parse_definition(name, text)
    assert parsed[name].fields == shipped[name].fields  # type: ignore[union-attr]


def test_definitions_written_by_rosbags_parse(shipped: InterfaceSet) -> None:
    typesys = pytest.importorskip("rosbags.typesys")
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    for name in sorted(set(store.fielddefs) & set(shipped)):
        text, _ = store.generate_msgdef(name, ros_version=2)
        parsed = parse_definition(name, text)
        for key, spec in parsed.items():
            known = shipped[key]
            assert isinstance(known, MessageSpec)
            assert [(f.name, f.type) for f in spec.fields] == [
                (f.name, f.type) for f in known.fields
            ], key


ROSBAG2_STYLE = (
    "# The stamp should store the time at which this goal was requested.\n"
    "builtin_interfaces/Time stamp\n"
    "\n"
    "# The id provides a way to associate feedback and\n"
    "string id\n"
    f"\n{BAR}\n"
    "MSG: builtin_interfaces/Time\n"
    "# This message communicates ROS Time defined here:\n"
    "\n"
    "# The seconds component, valid over all int32 values.\n"
    "int32 sec\n"
    "\n"
    "# The nanoseconds component, valid in the range [0, 1e9).\n"
    "uint32 nanosec"
)


def test_rosbag2_text_with_comments() -> None:
    parsed = parse_definition("actionlib_msgs/GoalID", ROSBAG2_STYLE)
    assert list(parsed) == ["actionlib_msgs/msg/GoalID", "builtin_interfaces/msg/Time"]
    goal_id = parsed["actionlib_msgs/msg/GoalID"]
    assert [f.name for f in goal_id.fields] == ["stamp", "id"]
    assert goal_id.source.startswith("# The stamp") and goal_id.source.endswith("string id\n")
    assert [f.name for f in parsed["builtin_interfaces/msg/Time"].fields] == ["sec", "nanosec"]


def test_three_part_msg_lines_and_references() -> None:
    text = (
        "# defines a message that includes a field of a custom message type\n"
        "my_msgs/BasicMsg my_basic_field\n"
        f"{BAR}\n"
        "MSG: my_msgs/msg/BasicMsg\n"
        "# defines a message with a primitive type field\n"
        "float32 my_float\n"
    )
    parsed = parse_definition("my_msgs/msg/ExampleMsg", text)
    assert list(parsed) == ["my_msgs/msg/ExampleMsg", "my_msgs/msg/BasicMsg"]
    assert parsed["my_msgs/msg/ExampleMsg"].fields[0].type.base == "my_msgs/msg/BasicMsg"


def test_ros1_style_bare_header_means_std_msgs_header() -> None:
    text = (
        "Header header\nfloat64 x\n"
        f"{BAR}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
        f"{BAR}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    )
    parsed = parse_definition("my_pkg/msg/Stamped", text)
    assert parsed["my_pkg/msg/Stamped"].fields[0].type.base == "std_msgs/msg/Header"


def test_concatenate_uses_generated_text_when_a_spec_has_no_source() -> None:
    bare = parse_message("int8 A=1\nint8 a 2\n", "p/msg/T")
    spec = MessageSpec(bare.name, bare.fields, bare.constants)
    assert concatenate_definition("p/msg/T", {"p/msg/T": spec}) == "int8 A=1\nint8 a 2\n"


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        ("p/Missing m\n", 1, "no 'MSG: p/Missing' section"),
        (f"int8 a\n{BAR}\nnot a header\n", 3, "expected 'MSG: pkg/Type'"),
        (f"int8 a\n{BAR}\nIDL: p/msg/X\n", 3, "ros2idl sections are not supported"),
        (f"int8 a\n{BAR}\nMSG: p/x\n", 3, "invalid type name"),
        (f"int8 a\n{BAR}\nMSG: p/msg/X\nint8 x\nint99 y\n", 5, "unknown primitive type"),
        (f"X x\n{BAR}\nMSG: p/X\nint8 a\n{BAR}\nMSG: p/X\nint8 b\n", 6, "defined twice"),
        (f"X x\n{BAR}\n", 3, "expected 'MSG: pkg/Type'"),
    ],
)
def test_malformed_definitions(text: str, line: int, fragment: str) -> None:
    with pytest.raises(InterfaceError) as info:
        parse_definition("p/msg/T", text)
    assert fragment in info.value.reason
    assert info.value.line == line
    assert info.value.path == "<definition of p/msg/T>"


def test_bad_definition_arguments(shipped: InterfaceSet) -> None:
    with pytest.raises(InterfaceError):
        parse_definition("not a name", "int8 a\n")
    with pytest.raises(InterfaceError):
        parse_definition("p/msg/T", b"int8 a\n")  # type: ignore[arg-type]
    with pytest.raises(InterfaceError, match="not a message type"):
        concatenate_definition("std_srvs/srv/Empty", shipped)
    with pytest.raises(InterfaceError, match=r"unknown type p/msg/Gone \(needed by p/msg/T\)"):
        concatenate_definition("p/msg/T", {"p/msg/T": parse_message("Gone g\n", "p/msg/T")})


def test_rosbag2_service_event_schema_holds_the_srv_text(shipped: InterfaceSet) -> None:
    name = "example_interfaces/srv/AddTwoInts_Event"
    parsed = parse_definition(name, "int64 a\nint64 b\n---\nint64 sum\n")
    assert list(parsed) == [
        name,
        "example_interfaces/srv/AddTwoInts_Request",
        "example_interfaces/srv/AddTwoInts_Response",
    ]
    for key, spec in parsed.items():
        assert spec.fields == shipped[key].fields  # type: ignore[union-attr]
    with pytest.raises(InterfaceError, match="exactly one '---'") as info:
        parse_definition(name, "int64 a\n---\n---\n")
    assert info.value.line == 3


def test_definition_of_an_action_feedback_message(shipped: InterfaceSet) -> None:
    name = "example_interfaces/action/Fibonacci_FeedbackMessage"
    text = concatenate_definition(name, shipped)
    assert "MSG: example_interfaces/action/Fibonacci_Feedback\nint32[] sequence\n" in text
    assert "MSG: unique_identifier_msgs/UUID\nuint8[16] uuid\n" in text
    assert set(parse_definition(name, text)) == {
        name,
        "example_interfaces/action/Fibonacci_Feedback",
        "unique_identifier_msgs/msg/UUID",
    }
