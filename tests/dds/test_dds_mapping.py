"""ROS 2's DDS mapping facts (names, types, headers, USER_DATA) and the discovery settings."""

from __future__ import annotations

import pytest

from aiorobo import TransportError
from aiorobo.transport.dds._config import (
    discovery_range,
    domain_config,
    is_loopback_only,
    loopback_config,
    static_peers,
)
from aiorobo.transport.dds._names import (
    REQUEST_HEADER,
    TopicRole,
    dds_type_name,
    format_user_data,
    parse_user_data,
    reply_topic,
    request_topic,
    split_dds_topic,
    topic_name,
)


def test_names_and_types_as_rmw_cyclonedds_writes_them() -> None:
    assert topic_name("/chatter") == "rt/chatter"
    assert request_topic("/add_two_ints") == "rq/add_two_intsRequest"
    assert reply_topic("/add_two_ints") == "rr/add_two_intsReply"
    assert dds_type_name("std_msgs/msg/String") == "std_msgs::msg::dds_::String_"
    assert (
        dds_type_name("example_interfaces/srv/AddTwoInts_Request")
        == "example_interfaces::srv::dds_::AddTwoInts_Request_"
    )
    assert split_dds_topic("rt/robot1/chatter", "std_msgs::msg::dds_::String_") == (
        TopicRole.TOPIC,
        "/robot1/chatter",
        "std_msgs/msg/String",
    )
    assert split_dds_topic(
        "rq/addRequest", "example_interfaces::srv::dds_::AddTwoInts_Request_"
    ) == (
        TopicRole.REQUEST,
        "/add",
        "example_interfaces/srv/AddTwoInts",
    )
    assert split_dds_topic("ros_discovery_info", "rmw_dds_common::msg::dds_::X_") is None
    assert split_dds_topic("DCPSParticipant", "weird") is None


def test_request_header_and_user_data() -> None:
    assert REQUEST_HEADER.pack(0x0102030405060708, 9) == bytes.fromhex(
        "08070605040302010900000000000000"
    )
    data = format_user_data(clientid="1.2.3", typehash="RIHS01_ab")
    assert data == b"clientid=1.2.3;typehash=RIHS01_ab;"
    assert parse_user_data(data) == {"clientid": "1.2.3", "typehash": "RIHS01_ab"}
    assert parse_user_data(b"enclave=/;junk;=x;") == {"enclave": "/"}
    assert parse_user_data(None) == {}


def test_discovery_range_defaults_to_localhost_and_reads_the_environment() -> None:
    assert discovery_range(env={}) == "LOCALHOST"
    assert discovery_range(env={"ROS_AUTOMATIC_DISCOVERY_RANGE": "subnet"}) == "SUBNET"
    assert discovery_range("OFF", env={"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}) == "OFF"
    with pytest.raises(TransportError, match="LOCALHOST"):
        discovery_range(env={"ROS_AUTOMATIC_DISCOVERY_RANGE": "PLANET"})
    assert static_peers(env={"ROS_STATIC_PEERS": "10.0.0.2; host-b;"}) == ("10.0.0.2", "host-b")
    with pytest.raises(TransportError, match="peer"):
        static_peers(["bad peer<"])


def test_domain_configs() -> None:
    localhost = domain_config(range_="LOCALHOST", peers=("10.0.0.2",), lease=1.5)
    assert "<AllowMulticast>false</AllowMulticast>" in localhost
    assert '<Peer address="127.0.0.1"/><Peer address="10.0.0.2"/>' in localhost
    assert "<LeaseDuration>1500 ms</LeaseDuration>" in localhost
    assert is_loopback_only(domain_config(range_="LOCALHOST"))
    assert not is_loopback_only(localhost)  # a static peer elsewhere
    off = domain_config(range_="OFF")
    assert "<Tag>ros_discovery_off_" in off and "<Peers>" not in off
    assert domain_config(range_="SYSTEM_DEFAULT") == ""
    assert domain_config(range_="SYSTEM_DEFAULT", user_config="file:///x.xml") == "file:///x.xml"
    assert is_loopback_only(loopback_config(lease=2.0))
    assert not is_loopback_only(domain_config(range_="SUBNET"))
    with pytest.raises(TransportError, match="lease"):
        domain_config(range_="SUBNET", lease=0)
