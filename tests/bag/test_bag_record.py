"""Recording live traffic: read back with the mcap reader, rosbags and aiorobo itself."""

from __future__ import annotations

import random
from pathlib import Path

import anyio
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader as Rosbag2Reader
from rosbags.typesys import Stores, get_typestore

import aiorobo
from aiorobo import Node, QoS
from aiorobo.bag import BagError, read, read_raw, record
from interfaces.std_msgs.msg import String
from tests.bag.bag_helpers import record_traffic, sample_messages

pytestmark = pytest.mark.anyio


async def test_recorded_bag_reads_back_with_the_mcap_reader(tmp_path: Path) -> None:
    summary, sent = await record_traffic(tmp_path / "bag")
    assert summary.message_counts == {topic: len(msgs) for topic, msgs in sent.items()}
    assert sorted(p.name for p in (tmp_path / "bag").iterdir()) == ["bag_0.mcap", "metadata.yaml"]
    with open(tmp_path / "bag" / "bag_0.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        got: dict[str, list[bytes]] = {}
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "cdr"
            assert schema is not None and schema.encoding == "ros2msg"
            cls = aiorobo.get_interface(schema.name)
            assert schema.data.decode() == aiorobo.message_definition(cls)
            assert channel.metadata["topic_type_hash"] == aiorobo.type_hash(cls)
            assert channel.metadata["offered_qos_profiles"].startswith("- history: keep_last\n")
            assert message.publish_time <= message.log_time
            got.setdefault(channel.topic, []).append(message.data)
    assert got == {t: [aiorobo.serialize(m) for m in msgs] for t, msgs in sent.items()}


async def test_recorded_bag_reads_back_with_rosbags(tmp_path: Path) -> None:
    _, sent = await record_traffic(tmp_path / "bag")
    with Rosbag2Reader(tmp_path / "bag") as reader:
        assert reader.message_count == sum(len(m) for m in sent.values())
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}  # type: ignore[union-attr]
        assert qos["/chatter"][0].depth == 10
        assert qos["/chatter"][0].reliability.name == "RELIABLE"
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([tmp_path / "bag"], default_typestore=store) as reader:
        got: dict[str, list[object]] = {}
        for conn, _, raw in reader.messages():
            got.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    assert [m.data for m in got["/chatter"]] == [m.data for m in sent["/chatter"]]  # type: ignore[attr-defined]
    assert [(p.x, p.y, p.z) for p in got["/robot/point"]] == [  # type: ignore[attr-defined]
        (p.x, p.y, p.z) for p in sent["/robot/point"]
    ]
    assert [bytes(i.data) for i in got["/camera/image"]] == [  # type: ignore[attr-defined]
        bytes(i.data) for i in sent["/camera/image"]
    ]


async def test_bare_mcap_file_reads_with_rosbags_and_aiorobo(tmp_path: Path) -> None:
    _, sent = await record_traffic(tmp_path / "bag")
    bare = tmp_path / "bag" / "bag_0.mcap"
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([bare], default_typestore=store) as reader:
        assert reader.message_count == sum(len(m) for m in sent.values())
    got = [(t, m) for t, m, _ in read(bare, topics=["/robot/point"])]
    assert got == [("/robot/point", p) for p in sent["/robot/point"]]


async def test_read_filters_by_topic_and_time(tmp_path: Path) -> None:
    await record_traffic(tmp_path / "bag")
    raws = list(read_raw(tmp_path / "bag"))
    times = [r.log_time for r in raws]
    assert times == sorted(times)
    middle = times[len(times) // 2]
    later = list(read(tmp_path / "bag", start=middle))
    assert [t for _, _, t in later] == [t for t in times if t >= middle]
    earlier = list(read(tmp_path / "bag", topics=["/chatter"], end=middle))
    assert all(topic == "/chatter" and t < middle for topic, _, t in earlier)
    assert raws[0].type_name in (
        "std_msgs/msg/String",
        "geometry_msgs/msg/Point",
        "sensor_msgs/msg/Image",
    )


async def test_metadata_yaml_matches_rosbag2(tmp_path: Path) -> None:
    summary, sent = await record_traffic(tmp_path / "bag")
    data = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())
    info = data["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["bag_0.mcap"]
    assert info["message_count"] == sum(len(m) for m in sent.values())
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    chatter = topics["/chatter"]
    assert chatter["message_count"] == len(sent["/chatter"])
    assert chatter["topic_metadata"]["type"] == "std_msgs/msg/String"
    assert chatter["topic_metadata"]["offered_qos_profiles"][0]["history"] == "keep_last"
    assert info["duration"]["nanoseconds"] == summary.metadata.duration > 0


@pytest.mark.parametrize("compression", ["lz4", "none", "zstd"])
async def test_split_by_size_with_each_compression(tmp_path: Path, compression: str) -> None:
    noise = random.Random(7)
    msgs = sample_messages(4)
    msgs["/chatter"] = [String(data=noise.randbytes(600).hex()) for _ in range(40)]
    summary, _ = await record_traffic(
        tmp_path / "bag", msgs, compression=compression, max_bag_size=8192, chunk_size=4096
    )
    files = sorted(p.name for p in (tmp_path / "bag").glob("*.mcap"))
    assert 3 <= len(files) <= 20 and len(summary.metadata.files) == len(files)
    assert [f.path for f in summary.metadata.files] == [f"bag_{i}.mcap" for i in range(len(files))]
    got = [m for _, m, _ in read(tmp_path / "bag", topics=["/chatter"])]
    assert got == msgs["/chatter"]
    with Rosbag2Reader(tmp_path / "bag") as reader:
        assert reader.message_count == sum(len(v) for v in msgs.values())


async def test_new_topics_are_picked_up_and_excludes_apply(tmp_path: Path) -> None:
    async with (
        aiorobo.Context() as ctx,
        Node("late", context=ctx, parameter_services=False) as late,
        Node("rec", context=ctx, parameter_services=False) as rec,
    ):
        async with record(rec, output=tmp_path / "bag", exclude="^/private") as recorder:
            assert recorder.recorded_topics == []
            pub = late.create_publisher(String, "appears_later", 10)
            hidden = late.create_publisher(String, "private/x", 10)
            assert await pub.wait_for_subscribers(1, timeout=2)
            await pub.publish(String(data="caught"))
            await hidden.publish(String(data="not recorded"))
            await anyio.wait_all_tasks_blocked()  # the recorder has taken what it gets
        assert recorder.recorded_topics == ["/appears_later"]
    assert [(t, m.data) for t, m, _ in read(tmp_path / "bag")] == [("/appears_later", "caught")]


async def test_explicit_topics_and_recorded_qos(tmp_path: Path) -> None:
    async with (
        aiorobo.Context() as ctx,
        Node("talk", context=ctx, parameter_services=False) as talk,
        Node("rec", context=ctx, parameter_services=False) as rec,
    ):
        a = talk.create_publisher(String, "a", qos=QoS.sensor_data())
        b = talk.create_publisher(String, "b", 10)
        async with record(rec, ["a"], output=tmp_path / "bag") as recorder:
            assert await a.wait_for_subscribers(1, timeout=2)
            await a.publish(String(data="x"))
            await b.publish(String(data="y"))
            await anyio.wait_all_tasks_blocked()  # the recorder has taken what it gets
        assert recorder.recorded_topics == ["/a"]
    raw = list(read_raw(tmp_path / "bag"))
    assert [r.topic for r in raw] == ["/a"]
    assert raw[0].schema.qos_profiles[0].reliability.name == "BEST_EFFORT"
    assert raw[0].schema.qos_profiles[0].depth == 5


async def test_existing_output_is_a_clear_error(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    async with Node("rec", parameter_services=False) as rec:
        with pytest.raises(BagError, match="already exists"):
            async with record(rec, output=tmp_path / "bag"):
                pass
