"""Nothing lost without being counted: KEEP_LAST accounting and the KEEP_ALL flush on close."""

from __future__ import annotations

import anyio
import pytest

from aiorobo import History, Node, QoS, WouldBlock
from aiorobo.testing.transport_conformance import ContextPair as Pair
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio
WAIT = 10.0


async def test_keep_last_sent_equals_received_plus_dropped(pair: Pair) -> None:
    async with (
        pair() as (a, b),
        Node("talker", context=a) as talker,
        Node("listener", context=b) as listener,
    ):
        pub = talker.create_publisher(String, "burst", qos=10)
        sub = listener.create_subscription(String, "burst", qos=5)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        assert await sub.wait_for_publishers(1, timeout=WAIT)
        sent = 0
        for n in range(2000):  # far faster than the reader, which takes nothing meanwhile
            await pub.publish(String(data=str(n)))
            sent += 1
        received = 0
        with anyio.fail_after(WAIT):
            while True:  # a marker until one arrives: every earlier loss is known by then
                sent += 1
                marker = f"end {sent}"
                await pub.publish(String(data=marker))
                await anyio.sleep(0.02)
                seen = []
                while True:
                    try:
                        seen.append(sub.receive_nowait().data)
                    except WouldBlock:
                        break
                received += len(seen)
                if marker in seen:
                    break
        stats = sub.statistics()  # received: reached the queue; taken: handed to the reader
        assert (stats.taken, stats.queued) == (received, 0)
        assert stats.dropped > 0
        assert stats.taken + stats.dropped == sent


async def test_keep_all_messages_accepted_before_close_all_arrive(pair: Pair) -> None:
    count, big = 1000, "x" * 20_000  # big: putting one takes longer than publishing one
    qos = QoS(depth=1000, history=History.KEEP_ALL)
    async with pair() as (a, b), Node("listener", context=b) as listener:
        sub = listener.create_subscription(String, "flush", qos=qos)
        got: list[str] = []

        async def read() -> None:
            async for msg in sub:  # slower than the publisher: its queue stays full
                got.append(msg.data.split()[0])
                if len(got) == count:
                    return
                if not len(got) % 100:
                    await anyio.sleep(0.005)

        async with anyio.create_task_group() as group:
            group.start_soon(read)
            async with Node("talker", context=a) as talker:
                pub = talker.create_publisher(String, "flush", qos=qos)
                assert await pub.wait_for_subscribers(1, timeout=WAIT)
                for n in range(count):
                    await pub.publish(String(data=f"{n} {big}"))
                pub.close()  # at once: what it accepted may still be on its way
            # the talker is closed, with messages still queued on their way
            with anyio.fail_after(WAIT):
                while len(got) < count:
                    await anyio.sleep(0.01)
        assert got == [str(n) for n in range(count)]
        assert sub.statistics().dropped == 0
