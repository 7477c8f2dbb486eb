"""get_interface, type_name/type_hash, message_definition, interface_from_definition,
load_interfaces."""

from __future__ import annotations

from pathlib import Path

import pytest

from aiorobo._errors import InterfaceError
from aiorobo._registry import (
    get_interface,
    interface_from_definition,
    load_interfaces,
    message_definition,
    type_hash,
    type_name,
)

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "my_robot_interfaces"
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"


def test_get_interface_spellings() -> None:
    from interfaces.action_tutorials_interfaces.action import Fibonacci
    from interfaces.example_interfaces.srv import AddTwoInts
    from interfaces.std_msgs.msg import String

    assert get_interface("std_msgs/msg/String") is String
    assert get_interface("std_msgs/String") is String
    assert get_interface("std_msgs::msg::dds_::String_") is String
    assert get_interface("example_interfaces/srv/AddTwoInts") is AddTwoInts
    assert get_interface("example_interfaces/AddTwoInts") is AddTwoInts
    assert get_interface("example_interfaces/srv/AddTwoInts_Request") is AddTwoInts.Request
    assert get_interface("action_tutorials_interfaces/action/Fibonacci") is Fibonacci
    assert type_name(String) == type_name(String(data="x")) == "std_msgs/msg/String"
    assert type_hash(String) == STRING_HASH


def test_unknown_names_suggest() -> None:
    with pytest.raises(InterfaceError, match="did you mean std_msgs/msg/String"):
        get_interface("std_msgs/msg/Strin")
    with pytest.raises(InterfaceError, match="unknown interface"):
        get_interface("no_such_pkg/msg/Thing")
    with pytest.raises(InterfaceError, match="invalid interface name"):
        get_interface("String")
    with pytest.raises(InterfaceError, match="not a ROS interface"):
        type_name(int)


def test_message_definition_round_trip() -> None:
    from interfaces.geometry_msgs.msg import PoseStamped

    text = message_definition(PoseStamped)
    assert text.startswith("std_msgs/Header header\n")
    assert "\nMSG: std_msgs/Header\n" in text and "\nMSG: geometry_msgs/Quaternion\n" in text
    assert "=" * 80 in text
    assert interface_from_definition("geometry_msgs/msg/PoseStamped", text) is PoseStamped


def test_interface_from_definition_builds_new_types() -> None:
    from interfaces.std_msgs.msg import Header

    header_text = message_definition(Header).split("\n", 0)[0]
    text = (
        "int32 x\nstd_msgs/Header header\n"
        + "=" * 80
        + "\nMSG: std_msgs/Header\n"
        + header_text.split("=" * 80)[0]
        + "=" * 80
        + "\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    )
    Thing = interface_from_definition("bag_pkg/msg/Thing", text)
    assert Thing.__ros_type__ == "bag_pkg/msg/Thing"
    assert Thing(x=3).x == 3 and Thing._nested_classes()["header"] is Header
    assert get_interface("bag_pkg/Thing") is Thing


def test_interface_from_definition_with_a_changed_known_type() -> None:
    from interfaces.std_msgs.msg import String

    old = interface_from_definition("std_msgs/msg/String", "string data\nint32 extra\n")
    assert old is not String and old(extra=1).extra == 1
    assert get_interface("std_msgs/msg/String") is String  # the shipped one is not replaced


def test_load_interfaces_user_package() -> None:
    classes = load_interfaces(EXAMPLE)
    RobotStatus = get_interface("my_robot_interfaces/msg/RobotStatus")
    assert classes["my_robot_interfaces/msg/RobotStatus"] is RobotStatus
    status = RobotStatus(robot_name="r2d2", battery_level=0.75, motors_enabled=True)
    assert status.current_pose.orientation.w == 1.0
    SetMode = get_interface("my_robot_interfaces/SetMode")
    assert SetMode.Response(success=True, message="ok").success
    Navigate = get_interface("my_robot_interfaces/action/Navigate")
    feedback = Navigate.Feedback(distance_remaining=2.5)
    assert feedback.current_pose.header.frame_id == ""
    assert Navigate.SendGoal.Request().goal.target_pose.pose.position.x == 0.0
    assert len({cls.__ros_hash__ for cls in classes.values()}) == len(classes)


def test_load_interfaces_errors(tmp_path: Path) -> None:
    with pytest.raises(InterfaceError):
        load_interfaces(tmp_path)
    bad = tmp_path / "bad_pkg" / "msg"
    bad.mkdir(parents=True)
    (bad / "Broken.msg").write_text("nope_msgs/Missing thing\n")
    with pytest.raises(InterfaceError, match="Missing"):
        load_interfaces(tmp_path / "bad_pkg")
