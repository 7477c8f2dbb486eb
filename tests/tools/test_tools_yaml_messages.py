"""YAML/JSON <-> messages: validation errors name the field and the reason; printing follows
``ros2 topic echo`` (block YAML, arrays shortened unless full)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aiorobo import get_interface
from aiorobo.tools.echo import EchoFormatter, flatten
from aiorobo.tools.yaml_messages import (
    MessageInputError,
    field_value,
    message_from_text,
    message_to_data,
    message_to_yaml,
)

PoseStamped = get_interface("geometry_msgs/msg/PoseStamped")
String = get_interface("std_msgs/msg/String")
Image = get_interface("sensor_msgs/msg/Image")


def test_nested_yaml_builds_a_validated_message() -> None:
    msg = message_from_text(
        PoseStamped, "{header: {stamp: {sec: 3}, frame_id: map}, pose: {position: {x: 1.5}}}"
    )
    assert msg.header.stamp.sec == 3
    assert msg.header.frame_id == "map"
    assert msg.pose.position.x == 1.5
    assert msg.pose.orientation.w == 1.0  # defaults kept


def test_json_is_accepted_too() -> None:
    assert message_from_text(String, '{"data": "hi"}').data == "hi"
    assert message_from_text(String, "").data == ""


@pytest.mark.parametrize(
    ("text", "field", "reason"),
    [
        ("{header: {stamp: {sec: x}}}", "header.stamp.sec", "int32"),
        ("{header: {stamps: 1}}", "header.stamps", "no such field"),
        ("{posse: 1}", "posse", "the fields are: header, pose"),
        ("{header: {stamp: {sec: 99999999999}}}", "header.stamp.sec", "[-2147483648, 2147483647]"),
    ],
)
def test_errors_name_the_field_and_the_reason(text: str, field: str, reason: str) -> None:
    with pytest.raises(MessageInputError) as caught:
        message_from_text(PoseStamped, text)
    assert caught.value.field == field
    assert reason in caught.value.reason
    assert str(caught.value).startswith("geometry_msgs/msg/PoseStamped: field ")


def test_bad_yaml_and_non_mappings_are_reported() -> None:
    with pytest.raises(MessageInputError, match=r"invalid YAML \(line 1, column 10\)"):
        message_from_text(String, "{data: [1}")
    with pytest.raises(MessageInputError, match="expected a mapping"):
        message_from_text(String, "[1, 2]")


def test_yaml_output_matches_ros2_echo_layout() -> None:
    msg = message_from_text(PoseStamped, "{header: {stamp: {sec: 1}, frame_id: map}}")
    assert message_to_yaml(msg).splitlines()[:6] == [
        "header:",
        "  stamp:",
        "    sec: 1",
        "    nanosec: 0",
        "  frame_id: map",
        "pose:",
    ]
    assert message_to_yaml(String(data="a: b")) == "data: 'a: b'\n"


def test_long_arrays_are_shortened_unless_full() -> None:
    image = Image(data=np.arange(100, dtype=np.uint8))
    assert message_to_data(image)["data"] == "<uint8[100]: 0, 1, 2, ..., 97, 98, 99>"
    assert message_to_data(image, full=True)["data"] == list(range(100))
    assert message_to_data(Image(data=[1, 2, 3]))["data"] == [1, 2, 3]


def test_field_paths_and_errors() -> None:
    msg = message_from_text(PoseStamped, "{header: {frame_id: map}}")
    assert field_value(msg, "header.frame_id") == "map"
    assert field_value(Image(data=[5, 6, 7]), "data[1]") == 6
    with pytest.raises(MessageInputError, match=r"'header\.frame': no such field"):
        field_value(msg, "header.frame")
    with pytest.raises(MessageInputError, match=r"data\[9\]'?: no such index"):
        field_value(Image(data=[5]), "data[9]")


def test_echo_formats() -> None:
    msg = message_from_text(PoseStamped, "{header: {stamp: {sec: 1}, frame_id: map}}")
    assert EchoFormatter().format(String(data="Hello")) == "data: Hello\n---\n"
    assert EchoFormatter(field="data").format(String(data="Hello")) == "Hello\n---\n"
    assert EchoFormatter(field="header.stamp").format(msg) == "sec: 1\nnanosec: 0\n---\n"
    row = EchoFormatter("csv").format(msg)
    assert row == "1,0,map,0.0,0.0,0.0,0.0,0.0,0.0,1.0\n"
    decoded = json.loads(EchoFormatter("json").format(Image(data=np.arange(20, dtype=np.uint8))))
    assert decoded["data"] == list(range(20))  # JSON carries arrays in full
    assert flatten({"a": [1, {"b": 2}], "c": 3}) == [1, 2, 3]
