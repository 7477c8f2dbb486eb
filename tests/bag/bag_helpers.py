"""Shared helpers of the bag tests: live traffic from several nodes, recorded."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import anyio
import numpy as np

import aiorobo
from aiorobo import Node
from aiorobo.bag import RecordSummary, record
from interfaces.geometry_msgs.msg import Point
from interfaces.sensor_msgs.msg import Image
from interfaces.std_msgs.msg import String


def sample_messages(n: int = 12) -> dict[str, list[Any]]:
    """What three talkers publish: strings, points and small images."""
    return {
        "/chatter": [String(data=f"hello {i}") for i in range(n)],
        "/robot/point": [Point(x=float(i), y=-1.5 * i, z=0.25) for i in range(n)],
        "/camera/image": [
            Image(
                height=2,
                width=3,
                encoding="mono8",
                step=3,
                data=np.arange(6, dtype=np.uint8) + i,
            )
            for i in range(n)
        ],
    }


async def record_traffic(
    output: Path, messages: dict[str, list[Any]] | None = None, **options: Any
) -> tuple[RecordSummary, dict[str, list[Any]]]:
    """Three talker nodes publish while a fourth records everything (``-a``)."""
    messages = messages or sample_messages()
    async with aiorobo.Context() as ctx:
        talkers = [Node(f"talker{i}", context=ctx, parameter_services=False) for i in range(3)]
        async with (
            talkers[0] as a,
            talkers[1] as b,
            talkers[2] as c,
            Node("recorder", context=ctx, parameter_services=False) as rec,
        ):
            pubs = {
                topic: node.create_publisher(type(msgs[0]), topic, qos=10)
                for node, (topic, msgs) in zip((a, b, c), messages.items(), strict=True)
            }
            async with record(rec, output=output, **options) as recorder:
                for pub in pubs.values():
                    assert await pub.wait_for_subscribers(1, timeout=2)
                length = max(len(m) for m in messages.values())
                for i in range(length):
                    for topic, pub in pubs.items():
                        if i < len(messages[topic]):
                            await pub.publish(messages[topic][i])
                    await anyio.sleep(0.002 if i % 8 == 0 else 0)
            assert recorder.summary is not None
            return recorder.summary, messages
