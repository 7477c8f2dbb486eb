"""rmw_zenoh's wire format, checked against a raw zenoh-python session (no aiorobo on it)."""

from __future__ import annotations

import re
import time
from collections.abc import Iterator

import anyio
import pytest
import zenoh

from aiorobo import Context, Node, serialize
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
            (KEY.replace("df668c", "000000"), cdr, pack_attachment(3, stamp, gid)),  # hash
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
        # numbers before 42 (1, 2 with bad CDR, 3 on another hash, 4-41 never sent)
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
