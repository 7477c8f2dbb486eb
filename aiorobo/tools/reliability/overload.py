"""Overload runs: a publisher at full speed into a subscriber that reads slowly.

- KEEP_ALL: the subscriber's queue never holds more than its depth, nothing is lost, and the
  publisher is slowed down to the reader's pace (backpressure reaches it).
- KEEP_LAST: the publisher keeps its own pace (it outruns the reader; its rate with a fast
  reader in the same run is printed beside it); every message is received or counted as
  dropped.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import anyio

from aiorobo import Context, Node
from aiorobo.qos import History, QoS
from aiorobo.tools.reliability._metrics import rss_bytes

__all__ = ["OverloadResult", "run_overload"]

DEPTH = 50


@dataclasses.dataclass
class OverloadResult:
    """The figures of one overload run."""

    transport: str
    history: str
    sent: int
    received: int
    dropped: int
    max_queued: int
    fast_reader_rate: float  #: the publisher's msg/s with a reader that keeps up
    slow_reader_rate: float  #: the publisher's msg/s with the slow reader
    reader_rate: float  #: the slow reader's msg/s
    rss_growth: int

    def problems(self) -> list[str]:
        """Every broken promise of the run."""
        found = []
        if self.max_queued > DEPTH:
            found.append(f"the queue held {self.max_queued} > depth {DEPTH}")
        if self.history == "KEEP_ALL":
            if self.received != self.sent:
                found.append(f"KEEP_ALL lost {self.sent - self.received} of {self.sent}")
            if self.slow_reader_rate > 2 * self.reader_rate + 50:
                found.append("backpressure did not reach the publisher")
        else:
            if self.sent != self.received + self.dropped:
                found.append(f"sent {self.sent} != received {self.received} + {self.dropped}")
            # held back by the reader, the publisher would have sent what the reader took plus
            # one queue; the rates of the two runs are figures, not a check (load slows both)
            if self.sent <= self.received + DEPTH:
                found.append("the slow reader held the KEEP_LAST publisher back")
        return found

    def line(self) -> str:
        """The figures, as one line."""
        return (
            f"overload {self.transport} {self.history:<9} publisher {self.slow_reader_rate:>9,.0f}"
            f" msg/s (fast reader: {self.fast_reader_rate:,.0f}), reader {self.reader_rate:,.0f}"
            f" msg/s, sent {self.sent:,} received {self.received:,} dropped {self.dropped:,},"
            f" max queued {self.max_queued}, RSS {self.rss_growth / 1e3:+.0f} kB"
        )


async def _rate(node: Node, topic: str, qos: QoS, seconds: float, delay: float) -> dict[str, Any]:
    from interfaces.std_msgs.msg import String

    pub = node.create_publisher(String, topic, qos=qos)
    sub = node.create_subscription(String, topic, qos=qos)
    await pub.wait_for_subscribers(1, timeout=10)
    msg = String(data="x" * 64)
    sent = received = max_queued = 0

    async def read() -> None:
        nonlocal received, max_queued
        async for _ in sub:
            received += 1
            max_queued = max(max_queued, sub.statistics().queued)
            if delay:
                await anyio.sleep(delay)
            elif received % 64 == 0:
                await anyio.lowlevel.checkpoint()

    rss_before = rss_bytes()
    async with anyio.create_task_group() as tg:
        tg.start_soon(read)
        start = anyio.current_time()
        while anyio.current_time() - start < seconds:
            await pub.publish(msg)
            sent += 1
        elapsed = anyio.current_time() - start
        read_at_end = received
        # until every message sent is taken by the reader or counted as dropped (bounded: a
        # loss the subscription cannot see shows in the result as sent != received + dropped)
        with anyio.move_on_after(10):
            while received + sub.statistics().dropped < sent:
                await anyio.sleep(0.01)  # (polling counters: there is no event to wait on)
        tg.cancel_scope.cancel()
    stats = sub.statistics()
    pub.close()
    sub.close()
    return {
        "sent": sent,
        "received": received,
        "dropped": stats.dropped,
        "max_queued": max_queued,
        "rate": sent / elapsed,
        "reader_rate": read_at_end / elapsed,
        "rss": rss_bytes() - rss_before,
    }


async def run_overload(
    context_options: dict[str, Any],
    *,
    keep_all: bool,
    seconds: float = 1.0,
    reader_delay: float = 0.002,
) -> OverloadResult:
    """Publish at full speed for ``seconds`` into a reader that sleeps ``reader_delay`` per
    message, after the same with a reader that keeps up (the baseline)."""
    history = History.KEEP_ALL if keep_all else History.KEEP_LAST
    qos = QoS(depth=DEPTH, history=history)
    async with Context(**context_options) as ctx, Node("overload", context=ctx) as node:
        fast = await _rate(node, "/overload/fast", qos, seconds / 2, 0.0)
        slow = await _rate(node, "/overload/slow", qos, seconds, reader_delay)
    return OverloadResult(
        transport=str(context_options.get("transport", "memory")),
        history=history.name,
        sent=slow["sent"],
        received=slow["received"],
        dropped=slow["dropped"],
        max_queued=slow["max_queued"],
        fast_reader_rate=fast["rate"],
        slow_reader_rate=slow["rate"],
        reader_rate=slow["reader_rate"],
        rss_growth=slow["rss"],
    )
