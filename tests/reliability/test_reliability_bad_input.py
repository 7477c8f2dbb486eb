"""Bad input: fuzzed CDR and .msg text (typed errors only, bounded memory, no hang), forged
Zenoh samples and liveliness tokens (dropped and counted, the graph stays right), CLI input."""

from __future__ import annotations

import contextlib
import json
import logging
import os
import struct
import time
import tracemalloc
from collections.abc import Iterator

import anyio
import pytest
import zenoh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import aiorobo
from aiorobo import AioroboError, Context, Node
from aiorobo.cli._app import app
from aiorobo.testing import wait_until
from aiorobo.testing.zenoh_router import router_process, zenoh_options
from aiorobo.tools.reliability.fuzz import CDR_TYPES, fuzz_cdr, fuzz_msg_parser
from aiorobo.transport.zenoh._keys import data_key, dds_type_name
from interfaces.std_msgs.msg import String

FUZZ_INPUTS = int(os.environ.get("AIOROBO_RELIABILITY_FUZZ_INPUTS", "3000"))
PEAK_LIMIT = 16 << 20
BLOCK = zenoh.CongestionControl.BLOCK


@pytest.mark.parametrize("loop", [fuzz_cdr, fuzz_msg_parser])
def test_mutation_loop_over_real_samples_gives_typed_errors_only(loop: object) -> None:
    result = loop(FUZZ_INPUTS, seed=7)  # type: ignore[operator]
    assert result.inputs == FUZZ_INPUTS
    assert result.untyped == []
    assert result.accepted + result.typed_errors == FUZZ_INPUTS
    assert result.typed_errors > FUZZ_INPUTS // 2 and result.accepted > 0
    assert result.peak_bytes < PEAK_LIMIT  # forged huge lengths never allocate their size
    # no input makes the decoder or the parser hang: the per-test timeout bounds the loop


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(CDR_TYPES),
    count=st.sampled_from([0x7FFFFFFF, 0xFFFFFFFF, 1 << 28, 1 << 20]),
    tail=st.binary(max_size=32),
)
def test_forged_lengths_allocate_nothing_big(name: str, count: int, tail: bytes) -> None:
    cls = aiorobo.get_interface(name)
    data = b"\x00\x01\x00\x00" + struct.pack("<I", count) * 3 + tail
    tracemalloc.start()
    try:
        with contextlib.suppress(AioroboError):
            aiorobo.deserialize(data, cls)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20


# -- forged Zenoh samples and tokens --------------------------------------------------------


@pytest.fixture(scope="module")
def router() -> Iterator[str]:
    with router_process() as endpoint:
        yield endpoint


def _raw_session(endpoint: str) -> zenoh.Session:
    config = zenoh.Config()
    for key, value in {"mode": "peer", "connect/endpoints": [endpoint],
                       "listen/endpoints": ["tcp/127.0.0.1:0"],
                       "scouting/multicast/enabled": False}.items():  # fmt: skip
        config.insert_json5(key, json.dumps(value))
    return zenoh.open(config)


def _attachment(seq: int, gid: bytes = b"\x01" * 16) -> bytes:
    return struct.pack("<qqB16s", seq, time.time_ns(), 16, gid)


async def _until_routed(raw: zenoh.Session, key: str, sub: aiorobo.Subscription[String]) -> None:
    """Put warm-up samples until one has arrived: the raw session then knows the subscription.

    Each warm-up comes from a GID of its own, as its publisher's first message: one put before
    the route existed is then no gap in a sequence, which the subscription would count as a
    drop."""
    warmup = aiorobo.serialize(String(data="warmup"))
    with anyio.fail_after(60):
        seq = 0
        while sub.statistics().received == 0:
            seq += 1
            raw.put(key, warmup, attachment=_attachment(1, b"\x02" + seq.to_bytes(15, "little")))
            for _ in range(10):
                if sub.statistics().received:
                    break
                await anyio.sleep(0.02)


@pytest.mark.anyio
@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_forged_samples_are_dropped_and_counted(router: str) -> None:
    good_key = data_key(
        0, "/forged", dds_type_name("std_msgs/msg/String"), aiorobo.type_hash(String)
    )
    wrong_hash_key = data_key(
        0, "/forged", dds_type_name("std_msgs/msg/String"), "RIHS01_" + "0" * 64
    )
    valid = aiorobo.serialize(String(data="real"))
    async with Context(**zenoh_options(router)) as ctx, Node("victim", context=ctx) as node:
        sub = node.create_subscription(String, "/forged", qos=100)
        raw = await anyio.to_thread.run_sync(_raw_session, router)
        try:
            await _until_routed(raw, good_key, sub)
            forged = [
                (good_key, valid, None),  # no attachment
                (good_key, valid, b"\x01\x02\x03"),  # a short attachment
                (good_key, valid, _attachment(1)[:-1] + b""),  # 32 bytes
                (good_key, valid, struct.pack("<qqB16s", 1, 0, 15, bytes(16))),  # bad length
                # sequence numbers from 1: a gap would count as a loss besides the bad sample
                (good_key, b"\x00\x01\x00\x00" + os.urandom(4 << 20), _attachment(1)),  # 4 MB junk
                (good_key, b"\x00\x01\x00\x00\xff\xff\xff\x7f", _attachment(2)),  # forged length
                (good_key, b"", _attachment(3)),  # empty payload
            ]
            # another type hash, from a publisher of its own: the subscription listens on the
            # exact key, so this one never reaches it (neither received nor counted)
            raw.put(wrong_hash_key, valid, attachment=_attachment(1, b"\x03" * 16))
            for key, payload, attachment in forged:
                # BLOCK: a loaded machine must not lose a forged sample on the way (4 MB)
                raw.put(key, payload, attachment=attachment, congestion_control=BLOCK)
            raw.put(good_key, valid, attachment=_attachment(4), congestion_control=BLOCK)
            with anyio.fail_after(60):  # generous: a loaded machine decodes 4 MB slowly
                warmups = 0
                while (msg := await sub.receive()).data == "warmup":
                    warmups += 1
                await wait_until(lambda: sub.statistics().dropped >= len(forged))
            assert msg.data == "real" and warmups >= 1
            await anyio.sleep(0.2)  # nothing else arrives
            stats = sub.statistics()
            assert stats.dropped == len(forged) and stats.received == warmups + 1
        finally:
            raw.close()


@pytest.mark.anyio
@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_malformed_liveliness_tokens_leave_the_graph_right(
    router: str, caplog: pytest.LogCaptureFixture
) -> None:
    zid = "abc123"
    bad = [
        f"@ros2_lv/0/{zid}/0/0/NN/%/%",  # a node token without its name
        f"@ros2_lv/0/{zid}/x/0/NN/%/%/bad_nid",  # a nid that is not a number
        f"@ros2_lv/0/{zid}/1/2/ZZ/%/%/bad_kind/%t/std_msgs::msg::dds_::String_/RIHS01_00/::,10:,:,:,,",
        f"@ros2_lv/0/{zid}/1/3/MP/%/%/short/%t",  # an entity with too few chunks
        f"@ros2_lv/0/{zid}/1/4/MP/%/%/bad_qos/%t/std_msgs::msg::dds_::String_/RIHS01_00/nonsense",
        f"@ros2_lv/0/{zid}/1/5/MS/%/%/bad_qos2/%t/std_msgs::msg::dds_::String_/RIHS01_00/9:9:9,x:,:,:,,",
    ]
    good = f"@ros2_lv/0/{zid}/7/7/NN/%/%/ok_node"
    with caplog.at_level(logging.WARNING, logger="aiorobo.transport.zenoh"):
        async with Context(**zenoh_options(router)) as ctx, Node("observer", context=ctx) as node:
            raw = await anyio.to_thread.run_sync(_raw_session, router)
            try:
                tokens = [raw.liveliness().declare_token(key) for key in bad]
                ok = raw.liveliness().declare_token(good)
                assert await node.graph.wait_for_node("/ok_node", timeout=5)
                await anyio.sleep(0.3)
                assert set(node.graph.node_names()) == {"/observer", "/ok_node"}
                assert "/t" not in node.graph.topic_names_and_types()
                assert node.graph.publishers("/t") == node.graph.subscriptions("/t") == []
                ok.undeclare()
                await wait_until(lambda: "/ok_node" not in node.graph.node_names())
                for token in tokens:
                    token.undeclare()
            finally:
                raw.close()
    ignored = [r for r in caplog.records if "invalid liveliness token" in r.getMessage()]
    assert len(ignored) == len(bad)  # each one dropped and reported once


# -- CLI input ------------------------------------------------------------------------------

runner = CliRunner()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["topic", "pub", "/x", "std_msgs/msg/String", "data: [unclosed"], "invalid YAML"),
        (["topic", "pub", "/x", "std_msgs/msg/String", "[1, 2]"], "error: "),
        (["--transport", "memory", "topic", "pub", "bad name!", "std_msgs/msg/String", "{}"], ""),
        (["--transport", "memory", "topic", "pub", "/x", "nope_msgs/msg/Nope", "{}"], "unknown"),
        (["reliability", "soak", "--transport", "carrier-pigeon", "--duration", "1"], "unknown"),
        (["reliability", "soak", "--duration", "-1"], ""),
    ],
)
def test_bad_cli_input_is_a_clear_error_with_exit_code_2(args: list[str], message: str) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    assert message in result.output
