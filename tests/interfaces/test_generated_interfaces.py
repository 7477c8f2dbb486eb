"""The generated interfaces package: hashes, constants, defaults, nesting, laziness."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from pydantic import ValidationError

from aiorobo._message import Action, Message, Service
from aiorobo.idl import ActionSpec, MessageSpec, ServiceSpec

# Reference hashes: the RIHS01 values of ROS 2 Jazzy's generated type descriptions.
# ruff: noqa: E501
REFERENCE_HASHES = {
    "std_msgs/msg/String": "df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    "geometry_msgs/msg/Point": "6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881",
    "builtin_interfaces/msg/Time": "b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
    "std_msgs/msg/Header": "f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
    "std_msgs/msg/Empty": "20b625256f32d5dbc0d04fee44f43c41e51c70d3502f84b4a08e7a9c26a96312",
    "std_msgs/msg/Char": "3ad2d04dd29ba19d04b16659afa3ccaedd691914b02a64e82e252f2fa6a586a9",
    "service_msgs/msg/ServiceEventInfo": (
        "41bcbbe07a75c9b52bc96bfd5c24d7f0fc0a08c0cb7921b3373c5732345a6f45"
    ),
    "unique_identifier_msgs/msg/UUID": (
        "1b8e8aca958cbea28fe6ef60bf6c19b683c97a9ef60bb34752067d0f2f7ab437"
    ),
    "action_msgs/msg/GoalInfo": "6398fe763154554353930716b225947f93b672f0fb2e49fdd01bb7a7e37933e9",
    "action_msgs/msg/GoalStatusArray": (
        "6c1684b00f177d37438febe6e709fc4e2b0d4248dca4854946f9ed8b30cda83e"
    ),
    "action_msgs/srv/CancelGoal": "573d8b0a534451d7bc2ac8c5ffde8ac14b8593b7001175d0cd6516dcbeb8689a",
    "std_srvs/srv/Empty": "5888399dedec5ccc85ea6451949fd2c9f97bfdf963f9a588821639fcd31b5d19",
    "std_srvs/srv/SetBool": "abe9e4bb6b41b40e6789712c00ec8871923e089af3f667a79992a428cff2da0a",
    "example_interfaces/srv/AddTwoInts": (
        "e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a"
    ),
    "example_interfaces/action/Fibonacci": (
        "9508051da1ea4658de144b09bd0690ff3de52104683d847aed764d2915906f51"
    ),
    "action_tutorials_interfaces/action/Fibonacci": (
        "525d2c3c8a3979003645ffa01186e360347194550426993cad2fb950058ab5a0"
    ),
    "tf2_msgs/action/LookupTransform": (
        "0b8adf6bc0b5958879e3265b41a457e03558fe523890a81252c70eba97a82c5d"
    ),
    "example_interfaces/msg/WString": (
        "32033e06d9dfe5468c5d6e1dc8b7a23c8910bad071cfd4e151a951d580e68dd8"
    ),
}
# Only prefixes are given in the notes for these.
REFERENCE_PREFIXES = {
    "example_interfaces/srv/AddTwoInts_Request": ("000c5fd9", "73508302"),
    "example_interfaces/srv/AddTwoInts_Response": ("de5c030d", "b44dcc2f"),
    "example_interfaces/srv/AddTwoInts_Event": ("32c1d140", "9b3ce6c8"),
    "example_interfaces/action/Fibonacci_SendGoal_Request": ("3d088942", "090a238"),
    "example_interfaces/action/Fibonacci_Goal": ("226cb437", "3255f51"),
    "example_interfaces/action/Fibonacci_Feedback": ("2b12e373", "4c8b42a9"),
    "rcl_interfaces/srv/GetParameters": ("bf9803d5", ""),
    "rcl_interfaces/srv/SetParameters": ("56eed9a6", ""),
    "rcl_interfaces/srv/ListParameters": ("3e6062bf", ""),
}


def _class(name: str) -> type:
    package, kind, short = name.split("/")
    cls: type = getattr(importlib.import_module(f"interfaces.{package}.{kind}"), short)
    return cls


@pytest.mark.parametrize("name", sorted(REFERENCE_HASHES))
def test_hash_matches_reference(name: str) -> None:
    cls = _class(name)
    assert cls.__ros_type__ == name  # type: ignore[attr-defined]
    assert cls.__ros_hash__ == "RIHS01_" + REFERENCE_HASHES[name]  # type: ignore[attr-defined]


@pytest.mark.parametrize("name", sorted(REFERENCE_PREFIXES))
def test_hash_matches_reference_prefix(name: str) -> None:
    start, end = REFERENCE_PREFIXES[name]
    digest = _class(name).__ros_hash__.removeprefix("RIHS01_")  # type: ignore[attr-defined]
    assert digest.startswith(start) and digest.endswith(end)


def test_constants_and_defaults() -> None:
    from interfaces.action_msgs.msg import GoalStatus
    from interfaces.geometry_msgs.msg import Quaternion
    from interfaces.sensor_msgs.msg import NavSatStatus
    from interfaces.service_msgs.msg import ServiceEventInfo

    assert GoalStatus.STATUS_SUCCEEDED == 4 and GoalStatus.STATUS_ABORTED == 6
    assert GoalStatus().status == 0
    assert Quaternion().w == 1.0 and Quaternion().x == 0.0
    assert NavSatStatus.STATUS_NO_FIX == -1
    info = ServiceEventInfo()
    assert info.client_gid.dtype == np.uint8 and info.client_gid.shape == (16,)
    assert ServiceEventInfo.RESPONSE_RECEIVED == 3


def test_defaults_from_files() -> None:
    from interfaces.rcl_interfaces.msg import ParameterDescriptor
    from interfaces.visualization_msgs.msg import Marker

    assert ParameterDescriptor().read_only is False
    assert Marker.ARROW == 0 and Marker().frame_locked is False


def test_fixed_arrays_validate() -> None:
    from interfaces.sensor_msgs.msg import CameraInfo

    info = CameraInfo()
    assert info.k.shape == (9,) and info.k.dtype == np.float64
    with pytest.raises(ValidationError):
        CameraInfo(k=[1.0] * 8)


def test_service_nesting() -> None:
    from interfaces.example_interfaces.srv import (
        AddTwoInts,
        AddTwoInts_Event,
        AddTwoInts_Request,
        AddTwoInts_Response,
    )

    assert issubclass(AddTwoInts, Service)
    assert AddTwoInts.Request is AddTwoInts_Request
    assert AddTwoInts.Response is AddTwoInts_Response
    assert AddTwoInts.Event is AddTwoInts_Event
    req = AddTwoInts.Request(a=2, b=3)
    assert AddTwoInts.Response(sum=req.a + req.b).sum == 5
    assert isinstance(AddTwoInts.__ros_spec__, ServiceSpec)
    assert AddTwoInts.__ros_spec__.request == AddTwoInts_Request.__ros_spec__
    event = AddTwoInts.Event(request=[req])
    assert event.request[0] == req
    with pytest.raises(ValidationError):
        AddTwoInts.Event(request=[req, req])  # request[<=1]
    with pytest.raises(TypeError):
        AddTwoInts()


def test_action_nesting() -> None:
    from interfaces.action_tutorials_interfaces.action import (
        Fibonacci,
        Fibonacci_SendGoal_Request,
    )

    assert issubclass(Fibonacci, Action)
    assert issubclass(Fibonacci.SendGoal, Service) and issubclass(Fibonacci.GetResult, Service)
    assert Fibonacci.SendGoal.Request is Fibonacci_SendGoal_Request
    goal = Fibonacci.SendGoal.Request(goal=Fibonacci.Goal(order=5))
    assert goal.goal.order == 5 and goal.goal_id.uuid.shape == (16,)
    fb = Fibonacci.Feedback(partial_sequence=[0, 1, 1])
    assert fb.partial_sequence.dtype == np.int32
    assert Fibonacci.GetResult.Response(result=Fibonacci.Result(sequence=[1])).status == 0
    assert Fibonacci.FeedbackMessage(feedback=fb).feedback == fb
    assert isinstance(Fibonacci.__ros_spec__, ActionSpec)
    assert Fibonacci.__ros_spec__.goal.name == "action_tutorials_interfaces/action/Fibonacci_Goal"
    assert Fibonacci.SendGoal.__ros_type__ == (
        "action_tutorials_interfaces/action/Fibonacci_SendGoal"
    )


def test_spec_is_recoverable_and_matches_files() -> None:
    from aiorobo import idl
    from aiorobo.codegen import shipped_root
    from interfaces.sensor_msgs.msg import Image

    spec = Image.__ros_spec__
    assert isinstance(spec, MessageSpec)
    parsed = idl.parse_file(shipped_root() / "sensor_msgs" / "msg" / "Image.msg")
    assert spec == parsed
    assert Image._nested_classes()["header"].__ros_type__ == "std_msgs/msg/Header"


def test_every_generated_type_builds_and_seals() -> None:
    from aiorobo.codegen import shipped_root

    count = 0
    root = shipped_root()
    for kind_init in sorted(root.glob("*/*/__init__.py")):
        package, kind = kind_init.parent.parent.name, kind_init.parent.name
        module = importlib.import_module(f"interfaces.{package}.{kind}")
        for name in module.__all__:
            cls = getattr(module, name)
            if isinstance(cls, type) and issubclass(cls, Message):
                msg = cls()
                msg._seal()
                assert msg._is_sealed() and msg.model_copy() == msg
                assert cls.__ros_hash__.startswith("RIHS01_") and len(cls.__ros_hash__) == 71
                count += 1
    from aiorobo import idl

    assert count == len(idl.load_tree(root).messages()) == 315


def test_lazy_package_dir_and_missing_name() -> None:
    import interfaces.std_msgs.msg as std

    assert "String" in dir(std) and "Header" in std.__all__
    with pytest.raises(AttributeError, match="Strin"):
        _ = std.Strin  # type: ignore[attr-defined]


def test_time_and_duration_have_helpers() -> None:
    from interfaces.builtin_interfaces.msg import Duration, Time

    assert (Time(sec=1) + Duration(sec=2)).sec == 3
