"""composition_interfaces and actionlib_msgs: shipped, hashed as Jazzy hashes them, usable."""

from __future__ import annotations

import pytest

import aiorobo

rosbags_typesys = pytest.importorskip("rosbags.typesys")


@pytest.mark.parametrize("name", ["GoalID", "GoalStatus", "GoalStatusArray"])
def test_actionlib_msgs_hash_equals_jazzy_store(name: str) -> None:
    store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
    canonical = f"actionlib_msgs/msg/{name}"
    cls = aiorobo.get_interface(canonical)
    assert aiorobo.type_hash(cls) == store.hash_rihs01(canonical)


def test_actionlib_goal_status_constants_and_wire() -> None:
    from interfaces.actionlib_msgs.msg import GoalStatus

    assert (GoalStatus.PENDING, GoalStatus.SUCCEEDED, GoalStatus.LOST) == (0, 3, 9)
    msg = GoalStatus(status=GoalStatus.ABORTED, text="x")
    msg.goal_id.id = "g"
    assert aiorobo.deserialize(aiorobo.serialize(msg), GoalStatus) == msg


def test_composition_interfaces_services_round_trip() -> None:
    from interfaces.composition_interfaces.srv import ListNodes, LoadNode, UnloadNode
    from interfaces.rcl_interfaces.msg import Parameter

    request = LoadNode.Request(
        package_name="demo_nodes_cpp",
        plugin_name="demo_nodes_cpp::Talker",
        remap_rules=["chatter:=talk"],
        parameters=[Parameter(name="rate")],
    )
    assert aiorobo.deserialize(aiorobo.serialize(request), LoadNode.Request) == request
    response = LoadNode.Response(success=True, full_node_name="/talker", unique_id=2**64 - 1)
    assert aiorobo.deserialize(aiorobo.serialize(response), LoadNode.Response) == response
    assert aiorobo.serialize(ListNodes.Request()) == bytes.fromhex("0001000000")
    assert list(ListNodes.Response.model_fields) == ["full_node_names", "unique_ids"]
    assert list(UnloadNode.Response.model_fields) == ["success", "error_message"]
    assert aiorobo.get_interface("composition_interfaces/srv/LoadNode") is LoadNode
