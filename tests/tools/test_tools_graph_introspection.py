"""Graph introspection, rendering and remote parameters on the memory transport, with the
sample nodes the CLI tests run in other processes."""

from __future__ import annotations

import shutil
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest

from aiorobo import Context, Node, RemoteParameters
from aiorobo.tools import param_tools
from aiorobo.tools.graph_render import GraphvizMissing, render, snapshot, to_dot, to_mermaid
from aiorobo.tools.introspection import (
    action_names_and_types,
    action_servers_and_clients,
    find_by_type,
    node_endpoints,
    node_names,
    service_names_and_types,
    topic_names_and_types,
)
from aiorobo.tools.node_loader import load_nodes

pytestmark = pytest.mark.anyio
#: the sample nodes the CLI tests run in other processes
SAMPLE_NODES = ("talker", "listener", "servers")
SAMPLES = Path(__file__).resolve().parents[1] / "cli" / "sample_nodes.py"


@pytest.fixture
async def graph_node() -> AsyncIterator[Node]:
    """A hidden CLI-like node beside a talker, a listener and the servers node."""
    async with Context(transport="memory") as ctx:
        nodes = [n for name in SAMPLE_NODES for n in load_nodes(f"{SAMPLES}:{name}")]
        for node in nodes:
            node.bind(ctx)
        cli_node = Node("_cli", context=ctx, parameter_services=False)
        async with nodes[0], nodes[1], nodes[2], cli_node as cli:
            yield cli


async def test_names_types_and_hidden_entities(graph_node: Node) -> None:
    assert node_names(graph_node) == ["/listener", "/servers", "/talker"]
    assert "/_cli" in node_names(graph_node, include_hidden=True)
    topics = topic_names_and_types(graph_node)
    assert topics["/chatter"] == ["std_msgs/msg/String"]
    assert not any("/_action/" in name for name in topics)
    assert "/fibonacci/_action/status" in topic_names_and_types(graph_node, include_hidden=True)
    services = service_names_and_types(graph_node)
    assert services["/add_two_ints"] == ["example_interfaces/srv/AddTwoInts"]
    assert "/talker/get_parameters" in services
    assert find_by_type(topics, "std_msgs/String") == ["/chatter"]
    assert find_by_type(services, "example_interfaces/srv/AddTwoInts") == ["/add_two_ints"]


async def test_actions_are_folded_from_their_services(graph_node: Node) -> None:
    assert action_names_and_types(graph_node) == {
        "/fibonacci": ["action_tutorials_interfaces/action/Fibonacci"]
    }
    servers, clients = action_servers_and_clients(graph_node, "/fibonacci")
    assert [s.node_fqn for s in servers] == ["/servers"] and clients == []


async def test_node_endpoints_group_like_ros2_node_info(graph_node: Node) -> None:
    info = node_endpoints(graph_node, "/servers")
    assert info.service_servers["/add_two_ints"] == ["example_interfaces/srv/AddTwoInts"]
    assert info.action_servers == {"/fibonacci": ["action_tutorials_interfaces/action/Fibonacci"]}
    assert "/rosout" in info.publishers
    talker = node_endpoints(graph_node, "/talker")
    assert talker.publishers["/chatter"] == ["std_msgs/msg/String"]
    assert node_endpoints(graph_node, "/listener").subscribers["/chatter"] == [
        "std_msgs/msg/String"
    ]


async def test_picture_dot_mermaid_and_svg(graph_node: Node, tmp_path: Path) -> None:
    picture = snapshot(graph_node)
    assert picture.nodes == ["/listener", "/servers", "/talker"]
    assert ("/talker", "/chatter") in picture.edges
    assert ("/chatter", "/listener") in picture.edges
    assert "/rosout" not in picture.topics  # debug topics hidden, as in rqt_graph
    dot = to_dot(picture)
    assert '"n:/talker" -> "t:/chatter";' in dot and '"t:/chatter" -> "n:/listener";' in dot
    mermaid = to_mermaid(picture)
    assert mermaid.startswith("flowchart LR\n") and '["/chatter"]' in mermaid
    assert "/rosout" in snapshot(graph_node, include_hidden=True).topics
    if shutil.which("dot"):
        svg = render(picture, "svg").decode()
        assert svg.lstrip().startswith("<?xml") and "/talker" in svg and "/chatter" in svg
    else:
        with pytest.raises(GraphvizMissing, match="apt-get install graphviz"):
            render(picture, "svg")


async def test_remote_parameters_dump_load_describe(graph_node: Node, tmp_path: Path) -> None:
    remote = RemoteParameters(graph_node, "/servers")
    dumped: dict[str, Any] = await param_tools.dump(remote, timeout=5)
    assert dumped == {
        "/servers": {"ros__parameters": {"gain": 1.5, "label": "robot", "use_sim_time": False}}
    }
    params = tmp_path / "params.yaml"
    params.write_text("/servers:\n  ros__parameters:\n    gain: 20.0\n    label: arm\n")
    results = dict(await param_tools.load(remote, str(params), timeout=5))
    assert results["label"].successful and not results["gain"].successful
    assert "range" in results["gain"].reason or "10" in results["gain"].reason
    assert await remote.get("label", timeout=5) == "arm"
    (descriptor,) = await remote.describe(["gain"], timeout=5)
    lines = param_tools.describe_lines(descriptor)
    assert lines[:3] == ["Parameter name: gain", "  Type: double", "  Description: a gain"]
    assert "    Max value: 10.0" in lines
    assert param_tools.value_line(5) == "Integer value is: 5"
    assert param_tools.value_line(True) == "Boolean value is: true"
