"""``busy_poll`` on DDS: after a sample the loop keeps polling the reader itself; once the
window passes without one it waits for the listener's wake-up again. Both QoS histories, both
loops; the default (0) polls nothing."""

from __future__ import annotations

from typing import Any

import anyio
import pytest

from aiorobo import Context, History, Node, QoS, TransportError
from aiorobo.testing import wait_until
from interfaces.std_msgs.msg import String
from tests.dds.dds_helpers import dds_options

pytestmark = pytest.mark.anyio
WAIT = 30
POLL = 0.5  # long enough that it is still polling when the test looks


@pytest.fixture(params=["asyncio", "trio"])
def anyio_backend(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.mark.parametrize("history", [History.KEEP_LAST, History.KEEP_ALL])
async def test_busy_poll_delivers_in_order_and_waits_for_a_wake_up_again(
    history: History,
) -> None:
    qos = QoS(depth=10, history=history)
    async with (
        Context("dds", **dds_options(), busy_poll=POLL) as polled,
        Context("dds", **dds_options()) as plain,
        Node("listener", context=polled) as listener,
        Node("talker", context=plain) as talker,
    ):
        pub = talker.create_publisher(String, "polled", qos=qos)
        sub = listener.create_subscription(String, "polled", qos=qos)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        link: Any = sub._link
        got = []
        with anyio.fail_after(WAIT):
            for n in range(20):
                await pub.publish(String(data=str(n)))
                got.append((await sub.receive()).data)
        assert got == [str(n) for n in range(20)]
        assert link.busy_polling  # it kept polling after the last sample
        await wait_until(lambda: not link.busy_polling, timeout=WAIT)  # the window passed
        await pub.publish(String(data="after"))  # wakes the loop through the listener
        with anyio.fail_after(WAIT):
            assert (await sub.receive()).data == "after"


async def test_the_default_does_not_poll() -> None:
    async with (
        Context("dds", **dds_options()) as a,
        Context("dds", **dds_options()) as b,
        Node("listener", context=a) as listener,
        Node("talker", context=b) as talker,
    ):
        pub = talker.create_publisher(String, "unpolled", qos=10)
        sub = listener.create_subscription(String, "unpolled", qos=10)
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        await pub.publish(String(data="one"))
        with anyio.fail_after(WAIT):
            assert (await sub.receive()).data == "one"
        assert not sub._link.busy_polling  # type: ignore[attr-defined]


@pytest.mark.parametrize("bad", [-0.1, 1.5])
async def test_busy_poll_out_of_range_is_refused(bad: float) -> None:
    with pytest.raises(TransportError, match="busy_poll"):
        async with Context("dds", **dds_options(), busy_poll=bad):
            pass
