"""A recorder process for the crash test: a talker publishes ``Count`` numbers at 200 Hz into
a recording, printing each number once published; the test kills it with SIGKILL."""

from __future__ import annotations

import sys

import anyio

from aiorobo import Node
from aiorobo.bag import record
from interfaces.std_msgs.msg import UInt32


async def main(output: str) -> None:
    async with Node("talker", parameter_services=False) as talker, Node("rec") as rec:
        pub = talker.create_publisher(UInt32, "count", 100)
        async with record(rec, ["count"], output=output):
            await pub.wait_for_subscribers(1, timeout=5)
            n = 0
            async for _ in talker.rate(200):
                await pub.publish(UInt32(data=n))
                print(n, flush=True)
                n += 1


if __name__ == "__main__":
    anyio.run(main, sys.argv[1])
