"""RIHS01 hashes against the reference values of the research notes and against rosbags."""

from __future__ import annotations

import hashlib
import json

import pytest

from aiorobo import InterfaceError
from aiorobo.idl import (
    InterfaceSet,
    MessageSpec,
    parse_message,
    type_description_json,
    type_hash,
)

# Full reference hashes (notes, section 3, table and text).
_TABLE = """
builtin_interfaces/msg/Time b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197
std_msgs/msg/Header f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01
std_msgs/msg/Empty 20b625256f32d5dbc0d04fee44f43c41e51c70d3502f84b4a08e7a9c26a96312
std_msgs/msg/Char 3ad2d04dd29ba19d04b16659afa3ccaedd691914b02a64e82e252f2fa6a586a9
service_msgs/msg/ServiceEventInfo 41bcbbe07a75c9b52bc96bfd5c24d7f0fc0a08c0cb7921b3373c5732345a6f45
unique_identifier_msgs/msg/UUID 1b8e8aca958cbea28fe6ef60bf6c19b683c97a9ef60bb34752067d0f2f7ab437
action_msgs/msg/GoalInfo 6398fe763154554353930716b225947f93b672f0fb2e49fdd01bb7a7e37933e9
action_msgs/msg/GoalStatusArray 6c1684b00f177d37438febe6e709fc4e2b0d4248dca4854946f9ed8b30cda83e
action_msgs/srv/CancelGoal 573d8b0a534451d7bc2ac8c5ffde8ac14b8593b7001175d0cd6516dcbeb8689a
std_srvs/srv/Empty 5888399dedec5ccc85ea6451949fd2c9f97bfdf963f9a588821639fcd31b5d19
std_srvs/srv/SetBool abe9e4bb6b41b40e6789712c00ec8871923e089af3f667a79992a428cff2da0a
example_interfaces/srv/AddTwoInts e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a
example_interfaces/action/Fibonacci 9508051da1ea4658de144b09bd0690ff3de52104683d847aed764d2915906f51
action_tutorials_interfaces/action/Fibonacci
    525d2c3c8a3979003645ffa01186e360347194550426993cad2fb950058ab5a0
tf2_msgs/action/LookupTransform 0b8adf6bc0b5958879e3265b41a457e03558fe523890a81252c70eba97a82c5d
example_interfaces/msg/WString 32033e06d9dfe5468c5d6e1dc8b7a23c8910bad071cfd4e151a951d580e68dd8
std_msgs/msg/String df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
geometry_msgs/msg/Point 6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881
"""
_WORDS = iter(_TABLE.split())
FULL = dict(zip(_WORDS, _WORDS, strict=True))

# Abbreviated reference hashes: (prefix, suffix).
ABBREVIATED = {
    "example_interfaces/srv/AddTwoInts_Request": ("000c5fd9", "73508302"),
    "example_interfaces/srv/AddTwoInts_Response": ("de5c030d", "b44dcc2f"),
    "example_interfaces/srv/AddTwoInts_Event": ("32c1d140", "9b3ce6c8"),
    "example_interfaces/action/Fibonacci_SendGoal_Request": ("3d088942", "090a238"),
    "example_interfaces/action/Fibonacci_SendGoal_Response": ("d8c07bb3", "6c512be1"),
    "example_interfaces/action/Fibonacci_Goal": ("226cb437", "3255f51"),
    "example_interfaces/action/Fibonacci_Feedback": ("2b12e373", "4c8b42a9"),
    "example_interfaces/action/Fibonacci_FeedbackMessage": ("c1de71af", "fe59bb2"),
    "type_description_interfaces/msg/FieldType": ("a70b6dd9", "caa6"),
    "rcl_interfaces/srv/GetParameters": ("bf9803d5", ""),
    "rcl_interfaces/srv/SetParameters": ("56eed9a6", ""),
    "rcl_interfaces/srv/ListParameters": ("3e6062bf", ""),
    "rcl_interfaces/srv/DescribeParameters": ("845b484d", ""),
    "rcl_interfaces/srv/GetParameterTypes": ("da199c87", ""),
    "rcl_interfaces/srv/SetParametersAtomically": ("0e192ef2", ""),
}

STRING_INPUT = (
    '{"type_description": {"type_name": "std_msgs/msg/String", "fields": [{"name": "data", '
    '"type": {"type_id": 17, "capacity": 0, "string_capacity": 0, "nested_type_name": ""}}]}, '
    '"referenced_type_descriptions": []}'
)
POINT_INPUT = (
    '{"type_description": {"type_name": "geometry_msgs/msg/Point", "fields": ['
    + ", ".join(
        f'{{"name": "{axis}", "type": {{"type_id": 11, "capacity": 0, "string_capacity": 0, '
        '"nested_type_name": ""}}'
        for axis in "xyz"
    )
    + ']}, "referenced_type_descriptions": []}'
)


@pytest.mark.parametrize("name", sorted(FULL))
def test_full_reference_hashes(shipped: InterfaceSet, name: str) -> None:
    assert type_hash(name, shipped) == "RIHS01_" + FULL[name]


@pytest.mark.parametrize("name", sorted(ABBREVIATED))
def test_abbreviated_reference_hashes(shipped: InterfaceSet, name: str) -> None:
    prefix, suffix = ABBREVIATED[name]
    digest = shipped.type_hash(name).removeprefix("RIHS01_")
    assert len(digest) == 64
    assert digest.startswith(prefix)
    assert digest.endswith(suffix)


@pytest.mark.parametrize(
    ("name", "expected"),
    [("std_msgs/msg/String", STRING_INPUT), ("geometry_msgs/msg/Point", POINT_INPUT)],
)
def test_documented_hash_inputs_byte_for_byte(
    shipped: InterfaceSet, name: str, expected: str
) -> None:
    text = type_description_json(name, shipped)
    assert text == expected
    digest = hashlib.sha256(text.encode()).hexdigest()
    assert shipped.type_hash(name) == f"RIHS01_{digest}" == "RIHS01_" + FULL[name]


def test_fibonacci_closure_is_sorted_and_complete(shipped: InterfaceSet) -> None:
    description = json.loads(shipped.type_description_json("example_interfaces/action/Fibonacci"))
    names = [d["type_name"] for d in description["referenced_type_descriptions"]]
    prefix = "example_interfaces/action/Fibonacci_"
    assert names == [
        "builtin_interfaces/msg/Time",
        *(
            prefix + suffix
            for suffix in [
                "Feedback",
                "FeedbackMessage",
                "GetResult",
                "GetResult_Event",
                "GetResult_Request",
                "GetResult_Response",
                "Goal",
                "Result",
                "SendGoal",
                "SendGoal_Event",
                "SendGoal_Request",
                "SendGoal_Response",
            ]
        ),
        "service_msgs/msg/ServiceEventInfo",
        "unique_identifier_msgs/msg/UUID",
    ]
    fields = description["type_description"]["fields"]
    assert [f["name"] for f in fields] == [
        "goal",
        "result",
        "feedback",
        "send_goal_service",
        "get_result_service",
        "feedback_message",
    ]
    assert all(f["type"]["type_id"] == 1 for f in fields)


def test_event_fields_are_bounded_sequences(shipped: InterfaceSet) -> None:
    description = json.loads(
        shipped.type_description_json("example_interfaces/srv/AddTwoInts_Event")
    )
    types = {f["name"]: f["type"] for f in description["type_description"]["fields"]}
    assert types["info"]["type_id"] == 1
    assert types["request"] == {
        "type_id": 97,
        "capacity": 1,
        "string_capacity": 0,
        "nested_type_name": "example_interfaces/srv/AddTwoInts_Request",
    }


def _field_types(text: str) -> list[tuple[int, int, int]]:
    spec = parse_message(text, "pkg/msg/T")
    description = json.loads(type_description_json("pkg/msg/T", {"pkg/msg/T": spec}))
    return [
        (f["type"]["type_id"], f["type"]["capacity"], f["type"]["string_capacity"])
        for f in description["type_description"]["fields"]
    ]


def test_type_ids_of_the_grammar() -> None:
    text = "\n".join(
        [
            "uint8[16] a",
            "int32[] b",
            "float64[<=3] c",
            "char d",
            "byte e",
            "bool f",
            "string<=5 g",
            "wstring<=7[<=3] h",
            "wstring i",
            "string[4] j",
            "int64 k 5",
            "uint8 K=3",
        ]
    )
    assert _field_types(text) == [
        (51, 16, 0),
        (150, 0, 0),
        (107, 3, 0),
        (3, 0, 0),
        (16, 0, 0),
        (15, 0, 0),
        (21, 0, 5),
        (118, 3, 7),
        (18, 0, 0),
        (65, 4, 0),
        (8, 0, 0),
    ]


def test_empty_message_hashes_its_dummy_member() -> None:
    assert _field_types("# nothing\n") == [(3, 0, 0)]


def test_defaults_and_constants_do_not_change_the_hash() -> None:
    plain = parse_message("int32 a\n", "pkg/msg/T")
    decorated = parse_message("int32 A=1\nint32 a 7 # seven\n", "pkg/msg/T")
    assert type_hash("pkg/msg/T", {"pkg/msg/T": plain}) == type_hash(
        "pkg/msg/T", {"pkg/msg/T": decorated}
    )


def test_unknown_nested_type_names_the_field() -> None:
    spec = parse_message("int32 a\npkg/Missing m\n", "pkg/msg/T", path="pkg/msg/T.msg")
    with pytest.raises(InterfaceError) as info:
        type_hash("pkg/msg/T", lambda name: {"pkg/msg/T": spec}[name])
    assert (info.value.path, info.value.line, info.value.column) == ("pkg/msg/T.msg", 2, 1)
    assert "pkg/msg/Missing" in str(info.value)


def test_unknown_top_type() -> None:
    with pytest.raises(InterfaceError, match="unknown type pkg/msg/Nope"):
        type_hash("pkg/msg/Nope", {})


def _closure_has_char(name: str, shipped: InterfaceSet) -> bool:
    pending, seen = [name], set()
    while pending:
        spec = shipped[pending.pop()]
        assert isinstance(spec, MessageSpec)
        for f in spec.fields:
            if f.type.base == "char":
                return True
            if not f.type.is_primitive and f.type.base not in seen:
                seen.add(f.type.base)
                pending.append(f.type.base)
    return False


def test_hashes_equal_rosbags_for_every_shared_message(shipped: InterfaceSet) -> None:
    typesys = pytest.importorskip("rosbags.typesys")
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    shared = sorted(set(store.fielddefs) & set(shipped))
    checked = 0
    for name in shared:
        if _closure_has_char(name, shipped):
            assert name in {
                "std_msgs/msg/Char",
                "service_msgs/msg/ServiceEventInfo",
                "rmw_dds_common/msg/Gid",  # char[16]
                "rmw_dds_common/msg/NodeEntitiesInfo",
                "rmw_dds_common/msg/ParticipantEntitiesInfo",
            }
            assert shipped.type_hash(name) != store.hash_rihs01(name)  # rosbags uses id 13
            continue
        assert shipped.type_hash(name) == store.hash_rihs01(name), name
        checked += 1
    assert checked >= 140
