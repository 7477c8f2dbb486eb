"""rmw_zenoh's wire format, checked against a raw zenoh-python session (no aiorobo on it)."""

from __future__ import annotations

import re
import time
from collections.abc import Iterator

import anyio
import pytest
import zenoh

from aiorobo import Context, IncompatibleType, Node, serialize
from aiorobo.testing import wait_until
from aiorobo.transport.zenoh._attachment import pack_attachment
from aiorobo.transport.zenoh._config import session_config
from aiorobo.transport.zenoh._tokens import gid_of
from interfaces.std_msgs.msg import String
from tests.zenoh.zenoh_helpers import zenoh_options

pytestmark = pytest.mark.anyio
DOMAIN = 7
HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
KEY = f"{DOMAIN}/wire/std_msgs::msg::dds_::String_/{HASH}"
WAIT = 5.0


@pytest.fixture
def raw_session(router: str) -> Iterator[zenoh.Session]:
    """A plain zenoh-python peer of the test router."""
    session = zenoh.open(session_config(connect=[router]))
    try:
        yield session
    finally:
        session.close()  # type: ignore[no-untyped-call]


def _tokens(session: zenoh.Session, selector: str) -> list[str]:
    replies = session.liveliness().get(selector, timeout=2)
    return [str(r.ok.key_expr) for r in replies if r.ok is not None]


async def test_raw_rmw_zenoh_sample_reaches_an_aiorobo_subscriber(
    router: str, raw_session: zenoh.Session
) -> None:
    gid = bytes(range(16))
    stamp = time.time_ns()
    cdr = bytes.fromhex("00010000") + (6).to_bytes(4, "little") + b"hello\x00"
    context = Context("zenoh", domain_id=DOMAIN, **zenoh_options(router))
    async with context as ctx, Node("listener", context=ctx) as node:
        sub = node.create_subscription(String, "wire", qos=10)
        await anyio.sleep(0.3)  # the subscriber's declaration reaches the other peer
        bad = [
            (KEY, cdr, None),  # no attachment
            (KEY, cdr, b"\x01" * 20),  # short attachment
            (KEY, b"\x00\x01\x00\x00\xff\xff", pack_attachment(2, stamp, gid)),  # bad CDR
            # another hash: the subscription listens on the exact key, so this never arrives
            (KEY.replace("df668c", "000000"), cdr, pack_attachment(3, stamp, gid)),
        ]
        for key, payload, attachment in bad:
            raw_session.put(key, payload, attachment=attachment)
        raw_session.put(KEY, cdr, attachment=pack_attachment(42, stamp, gid))
        with anyio.fail_after(WAIT):
            async for msg, info in sub.with_info():  # noqa: B007
                break
        assert msg.data == "hello"
        assert (info.sequence_number, info.source_timestamp, info.publisher_gid) == (
            42,
            stamp,
            gid,
        )
        stats = sub.statistics()
        # 2 samples without a usable attachment, and all 41 of the publisher's sequence
        # numbers before 42 (2 with bad CDR, 1 and 3 never reached it, 4-41 never sent)
        assert (stats.received, stats.dropped) == (1, 43)


async def test_aiorobo_publisher_sample_key_attachment_and_token(
    router: str, raw_session: zenoh.Session
) -> None:
    samples: list[zenoh.Sample] = []
    raw_sub = raw_session.declare_subscriber(f"{DOMAIN}/wire/**", samples.append)
    context = Context("zenoh", domain_id=DOMAIN, **zenoh_options(router))
    async with context as ctx, Node("talker", context=ctx) as node:
        pub = node.create_publisher(String, "wire", qos=10)
        zid = str(ctx.transport.session.zid())  # type: ignore[attr-defined]
        pattern = (
            rf"@ros2_lv/7/{zid}/\d+/\d+/MP/%/%/talker/%wire/std_msgs::msg::dds_::String_/"
            rf"{HASH}/::,10:,:,:,,"
        )
        node_pattern = rf"@ros2_lv/7/{zid}/(\d+)/\1/NN/%/%/talker"
        with anyio.fail_after(WAIT):
            while True:  # until the tokens have reached the router
                tokens = _tokens(raw_session, f"@ros2_lv/{DOMAIN}/{zid}/**")
                if any(re.fullmatch(pattern, t) for t in tokens):
                    break
                await anyio.sleep(0.05)
        assert len([t for t in tokens if re.fullmatch(node_pattern, t)]) == 1
        assert len([t for t in tokens if "/NN/" in t]) == 1
        (token,) = [t for t in tokens if re.fullmatch(pattern, t)]
        msg = String(data="to the wire")
        before = time.time_ns()
        await pub.publish(msg)
        await pub.publish(msg)
        await wait_until(lambda: len(samples) >= 2)
    raw_sub.undeclare()  # type: ignore[no-untyped-call]
    first, second = samples
    assert str(first.key_expr) == KEY
    assert first.payload.to_bytes() == serialize(msg)
    attachment = first.attachment
    assert attachment is not None
    data = attachment.to_bytes()
    stamp = int.from_bytes(data[8:16], "little")
    assert before <= stamp <= time.time_ns()
    assert data == pack_attachment(1, stamp, gid_of(token))
    assert second.attachment is not None
    assert second.attachment.to_bytes()[:8] == (2).to_bytes(8, "little")


BEST_EFFORT_QOS = "2::,5:,:,:,,"  # rmw_zenoh's QoS chunk of a BEST_EFFORT depth-5 publisher


def _raw_publisher_token(zid: str, topic: str, type_hash: str, eid: int) -> str:
    """An rmw_zenoh publisher token (node ``camera`` in the root namespace, nid 0)."""
    return (
        f"@ros2_lv/{DOMAIN}/{zid}/0/{eid}/MP/%/%/camera/%{topic}/std_msgs::msg::dds_::String_/"
        f"{type_hash}/{BEST_EFFORT_QOS}"
    )


async def test_best_effort_rmw_zenoh_publisher_reaches_a_default_subscription(
    router: str, raw_session: zenoh.Session
) -> None:
    # a sensor driver's SensorDataQoS publisher, in rmw_zenoh's format: token, key, attachment
    zid = str(raw_session.zid())
    token = _raw_publisher_token(zid, "scan", HASH, 1)
    liveliness = raw_session.liveliness()
    node_token = liveliness.declare_token(f"@ros2_lv/{DOMAIN}/{zid}/0/0/NN/%/%/camera")
    key = f"{DOMAIN}/scan/std_msgs::msg::dds_::String_/{HASH}"
    publisher = raw_session.declare_publisher(key, reliability=zenoh.Reliability.BEST_EFFORT)
    pub_token = liveliness.declare_token(token)
    cdr = serialize(String(data="best effort"))
    try:
        context = Context("zenoh", domain_id=DOMAIN, **zenoh_options(router))
        async with context as ctx, Node("listener", context=ctx) as node:
            # the graph knows the publisher before the subscription exists, so that its samples
            # count from the first one delivered (one put before the route is no loss)
            await wait_until(lambda: node.graph.publishers("scan"), timeout=WAIT)
            sub = node.create_subscription(String, "scan")  # the default: RELIABLE
            assert await sub.wait_for_publishers(1, timeout=WAIT)
            with anyio.fail_after(WAIT):
                seq = 0
                while sub.statistics().received == 0:  # until the subscriber reached the peer
                    seq += 1
                    publisher.put(
                        cdr, attachment=pack_attachment(seq, time.time_ns(), gid_of(token))
                    )
                    await anyio.sleep(0.05)
            msg = sub.receive_nowait()
            assert msg.data == "best effort"
            assert not sub.incompatible
            assert sub.statistics().dropped == 0
    finally:
        for entity in (pub_token, publisher, node_token):
            entity.undeclare()  # type: ignore[no-untyped-call]


async def test_rmw_zenoh_publisher_with_another_hash_is_one_incompatible_type(
    router: str, raw_session: zenoh.Session
) -> None:
    other_hash = "RIHS01_" + "ab" * 32
    zid = str(raw_session.zid())
    stale_token = _raw_publisher_token(zid, "scan2", other_hash, 1)
    good_token = _raw_publisher_token(zid, "scan2", HASH, 2)
    liveliness = raw_session.liveliness()
    entities = [liveliness.declare_token(f"@ros2_lv/{DOMAIN}/{zid}/0/0/NN/%/%/camera")]
    stale_key = f"{DOMAIN}/scan2/std_msgs::msg::dds_::String_/{other_hash}"
    good_key = f"{DOMAIN}/scan2/std_msgs::msg::dds_::String_/{HASH}"
    entities += [liveliness.declare_token(stale_token), liveliness.declare_token(good_token)]
    cdr = serialize(String(data="x"))
    try:
        context = Context("zenoh", domain_id=DOMAIN, **zenoh_options(router))
        async with context as ctx, Node("listener", context=ctx) as node:
            # both publishers in the graph first: their samples count from the first delivered
            await wait_until(lambda: len(node.graph.publishers("scan2")) == 2, timeout=WAIT)
            sub = node.create_subscription(String, "scan2")
            assert await sub.wait_for_publishers(1, timeout=WAIT)
            with anyio.fail_after(WAIT):
                async for event in sub.events():
                    if isinstance(event, IncompatibleType):
                        break
            assert isinstance(event, IncompatibleType)
            assert event.reason == f"same type name, different definition (hash {other_hash})"
            with anyio.fail_after(WAIT):
                seq = 0
                while sub.statistics().received == 0:
                    seq += 1
                    stamp = time.time_ns()
                    stale = pack_attachment(seq, stamp, gid_of(stale_token))
                    raw_session.put(stale_key, cdr, attachment=stale)
                    good = pack_attachment(seq, stamp, gid_of(good_token))
                    raw_session.put(good_key, cdr, attachment=good)
                    await anyio.sleep(0.05)
            infos = sub.with_info()
            senders = {(await anext(infos))[1].publisher_gid}
            while sub.statistics().queued:
                senders.add((await anext(infos))[1].publisher_gid)
            assert senders == {gid_of(good_token)}  # nothing of the other definition
            assert sub.publisher_count == 1 and len(sub.incompatible) == 1
            assert sub.statistics().dropped == 0
    finally:
        for entity in entities:
            entity.undeclare()  # type: ignore[no-untyped-call]
