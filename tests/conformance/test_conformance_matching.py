"""Matching by type: a peer with the same type name and another definition is refused once,
with the reason, on the transports that compare RIHS01 hashes (memory and Zenoh)."""

from __future__ import annotations

import anyio
import pytest

from aiorobo import IncompatibleType, Node, interface_from_definition, type_hash, type_name
from aiorobo.testing.transport_conformance import ContextPair

pytestmark = pytest.mark.anyio
WAIT = 30.0


async def test_same_type_name_with_another_hash_is_one_incompatible_type(
    pair: ContextPair, transport_name: str
) -> None:
    if transport_name == "dds":
        pytest.skip("on DDS the middleware compares the types itself (XTypes), without this event")
    old = interface_from_definition("conformance_msgs/msg/Reading", "int32 value\n")
    new = interface_from_definition("conformance_msgs/msg/Reading", "int32 value\nint32 more\n")
    assert type_name(old) == type_name(new) and type_hash(old) != type_hash(new)
    async with (
        pair() as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(old, "reading", qos=10)
        stale = listener.create_subscription(new, "reading", qos=10)
        fresh = listener.create_subscription(old, "reading", qos=10)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        with anyio.fail_after(WAIT):
            async for event in stale.events():
                if isinstance(event, IncompatibleType):
                    break
        assert isinstance(event, IncompatibleType)
        assert event.reason == f"same type name, different definition (hash {type_hash(old)})"
        assert event.remote.gid == pub.gid
        for n in range(3):
            await pub.publish(old(value=n))
        with anyio.fail_after(WAIT):
            got = [(await fresh.receive()).value for _ in range(3)]
        assert got == [0, 1, 2]
        # the three messages reached the matched subscription: none went to the stale one
        assert stale.statistics().received == 0 and stale.statistics().dropped == 0
        assert stale.publisher_count == 0 and pub.subscription_count == 1
        assert len(stale.incompatible) == 1
        refused = [e for e in pub.incompatible if isinstance(e, IncompatibleType)]
        assert [e.remote.gid for e in refused].count(stale.gid) == 1
