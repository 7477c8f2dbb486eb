"""Golden vectors for rmw_zenoh's wire formats (keys, tokens, QoS chunk, attachment, GID)."""

from __future__ import annotations

import struct

import pytest
import xxhash

from aiorobo.qos import Durability, History, Liveliness, QoS, Reliability
from aiorobo.transport._graph import EndpointKind
from aiorobo.transport.zenoh._attachment import (
    AttachmentError,
    pack_attachment,
    unpack_attachment,
)
from aiorobo.transport.zenoh._keys import data_key, dds_type_name, ros_type_name
from aiorobo.transport.zenoh._qos_chunk import encode_qos, parse_qos
from aiorobo.transport.zenoh._tokens import entity_token, gid_of, node_token, parse_token

STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
ADD_HASH = "RIHS01_e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a"
ZID = "aac3178e146ba6f1fc6e6a4085e77f21"


def test_dds_type_names_both_ways() -> None:
    assert dds_type_name("std_msgs/msg/String") == "std_msgs::msg::dds_::String_"
    assert dds_type_name("example_interfaces/srv/AddTwoInts") == (
        "example_interfaces::srv::dds_::AddTwoInts_"
    )
    assert dds_type_name("example_interfaces/action/Fibonacci_SendGoal") == (
        "example_interfaces::action::dds_::Fibonacci_SendGoal_"
    )
    assert ros_type_name("action_msgs::msg::dds_::GoalStatusArray_") == (
        "action_msgs/msg/GoalStatusArray"
    )
    assert ros_type_name("not a type") == ""
    with pytest.raises(ValueError):
        dds_type_name("String")


def test_data_keys_from_the_design_document() -> None:
    assert data_key(0, "/chatter", "std_msgs::msg::dds_::String_", STRING_HASH) == (
        f"0/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
    )
    assert data_key(0, "/robot1/chatter", "std_msgs::msg::dds_::String_", STRING_HASH) == (
        f"0/robot1/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
    )
    assert data_key(2, "/add_two_ints", "example_interfaces::srv::dds_::AddTwoInts_", ADD_HASH) == (
        f"2/add_two_ints/example_interfaces::srv::dds_::AddTwoInts_/{ADD_HASH}"
    )


@pytest.mark.parametrize(
    ("qos", "chunk"),
    [
        (QoS(depth=10), "::,10:,:,:,,"),
        (QoS(depth=5, reliability=Reliability.BEST_EFFORT), "2::,5:,:,:,,"),
        (QoS(depth=1, durability=Durability.TRANSIENT_LOCAL), ":1:,1:,:,:,,"),
        (QoS(depth=10, deadline=1.0), "::,10:1,0:,:,,"),
        (QoS(depth=42), "::,:,:,:,,"),
        (QoS(depth=7, history=History.KEEP_ALL), "::2,7:,:,:,,"),
        (
            QoS(liveliness=Liveliness.MANUAL_BY_TOPIC, liveliness_lease_duration=2.5),
            "::,10:,:,:3,2,500000000",
        ),
    ],
)
def test_qos_chunks_round_trip(qos: QoS, chunk: str) -> None:
    assert encode_qos(qos) == chunk
    assert parse_qos(chunk) == qos


def test_qos_chunk_parser_fills_baseline_and_rejects_garbage() -> None:
    assert parse_qos("::,:,:,:,,") == QoS(depth=42)
    assert parse_qos("4::,0:0,0:,:,,").reliability is Reliability.BEST_EFFORT
    assert parse_qos("4::,0:0,0:,:,,").depth == 42
    for bad in ("", "::,10:,:,:", "x::,10:,:,:,,", "::10:,:,:,,"):
        with pytest.raises(ValueError):
            parse_qos(bad)


def test_node_token_from_the_design_document() -> None:
    token = node_token(2, ZID, 0, "/", "listener")
    assert token == f"@ros2_lv/2/{ZID}/0/0/NN/%/%/listener"
    info = parse_token(token)
    assert (info.domain_id, info.zid, info.nid, info.kind) == (2, ZID, 0, None)
    assert (info.namespace, info.node_name, info.enclave) == ("/", "listener", "/")


def test_subscription_token_from_the_design_document() -> None:
    token = entity_token(
        2,
        ZID,
        0,
        10,
        EndpointKind.SUBSCRIPTION,
        "/",
        "listener",
        "/chatter",
        "std_msgs::msg::dds_::String_",
        STRING_HASH,
        QoS(depth=10),
    )
    assert token == (
        f"@ros2_lv/2/{ZID}/0/10/MS/%/%/listener/%chatter/std_msgs::msg::dds_::String_/"
        f"{STRING_HASH}/::,10:,:,:,,"
    )
    info = parse_token(token)
    assert info.kind is EndpointKind.SUBSCRIPTION
    assert (info.topic, info.dds_type, info.type_hash) == (
        "/chatter",
        "std_msgs::msg::dds_::String_",
        STRING_HASH,
    )
    assert info.qos == QoS(depth=10)


def test_namespaced_tokens_mangle_slashes() -> None:
    token = entity_token(
        0, "1f", 3, 4, EndpointKind.PUBLISHER, "/robot1", "talker", "/robot1/chatter",
        "std_msgs::msg::dds_::String_", STRING_HASH, QoS(depth=1),
    )  # fmt: skip
    assert "/MP/%/%robot1/talker/%robot1%chatter/" in token
    assert parse_token(token).topic == "/robot1/chatter"
    assert parse_token(token).namespace == "/robot1"


@pytest.mark.parametrize(
    "bad",
    [
        "@ros2_lv/0/1f/0/0/NN/%/%",
        "@ros2_lv/0/1f/0/0/NN/%/%/n/extra",
        "@ros2_lv/0/1f/0/1/XX/%/%/n/%t/T/H/::,10:,:,:,,",
        "@ros2_lv/0/1f/0/1/MP/%/%/n/%t/T/H",
        "@ros2_lv/0/1f/0/1/MP/%/%/n//T/H/::,10:,:,:,,",
        "other/0/1f/0/0/NN/%/%/n",
        "@ros2_lv/x/1f/0/0/NN/%/%/n",
    ],
)
def test_invalid_tokens_are_rejected(bad: str) -> None:
    with pytest.raises(ValueError):
        parse_token(bad)


def test_gid_is_xxh3_128_low_half_first() -> None:
    token = f"@ros2_lv/2/{ZID}/0/0/NN/%/%/listener"
    gid = gid_of(token)
    assert len(gid) == 16
    assert gid == xxhash.xxh3_128(token.encode()).digest()[::-1]
    value = xxhash.xxh3_128_intdigest(token.encode())
    assert gid[:8] == (value & (2**64 - 1)).to_bytes(8, "little")
    assert gid_of("") == bytes.fromhex("99aa06d3014798d86001c324468d497f")[::-1]


def test_attachment_layout_and_zenoh_ext_equivalence() -> None:
    gid = bytes(range(16))
    data = pack_attachment(1, 1_700_000_000_123_456_789, gid)
    assert len(data) == 33
    assert data[:8] == (1).to_bytes(8, "little")
    assert data[8:16] == (1_700_000_000_123_456_789).to_bytes(8, "little")
    assert data[16] == 0x10 and data[17:] == gid
    assert unpack_attachment(data) == (1, 1_700_000_000_123_456_789, gid)
    from zenoh.ext import Int64, z_serialize

    assert z_serialize((Int64(1), Int64(1_700_000_000_123_456_789), gid)).to_bytes() == data


@pytest.mark.parametrize(
    "bad",
    [
        None,
        b"",
        b"\x00" * 32,
        b"\x00" * 34,
        struct.pack("<qqB16s", 1, 1, 15, b"\x00" * 16),
        struct.pack("<qqB16s", -1, 1, 16, b"\x00" * 16),
        struct.pack("<qqB16s", 1, -5, 16, b"\x00" * 16),
    ],
)
def test_malformed_attachments_are_rejected(bad: bytes | None) -> None:
    with pytest.raises(AttachmentError):
        unpack_attachment(bad)
