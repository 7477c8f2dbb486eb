"""A child process for the multi-process Zenoh tests: ``zenoh_peer.py ROLE ENDPOINT [LEASE_MS]``.

Roles: ``talker`` (String on /chatter at 50 Hz), ``listener`` (prints ``got <data>``),
``server`` (AddTwoInts /add, a slow /slow, a slow Fibonacci action /fibonacci). Each prints
``ready`` once started and exits by itself after 60 s at the latest.
"""

from __future__ import annotations

import sys
from collections.abc import AsyncIterator
from typing import Any

import anyio

from aiorobo import Context, Node
from interfaces.action_tutorials_interfaces.action import Fibonacci, Fibonacci_Goal
from interfaces.example_interfaces.srv import AddTwoInts, AddTwoInts_Request, AddTwoInts_Response
from interfaces.std_msgs.msg import String

LIFETIME = 60.0


async def talker(node: Node) -> None:
    pub = node.create_publisher(String, "chatter", qos=10)
    print("ready", flush=True)
    n = 0
    async for _ in node.rate(50.0):
        n += 1
        await pub.publish(String(data=str(n)))


async def listener(node: Node) -> None:
    sub = node.create_subscription(String, "chatter", qos=10)
    print("ready", flush=True)
    async for msg in sub:
        print(f"got {msg.data}", flush=True)


async def server(node: Node) -> None:
    async def add(request: AddTwoInts_Request) -> AddTwoInts_Response:
        return AddTwoInts.Response(sum=request.a + request.b)

    async def slow(request: AddTwoInts_Request) -> AddTwoInts_Response:
        await anyio.sleep(30)
        return AddTwoInts.Response(sum=0)

    async def fibonacci(goal: Fibonacci_Goal) -> AsyncIterator[Any]:
        for _ in range(goal.order):
            yield Fibonacci.Feedback(partial_sequence=[0, 1])
            await anyio.sleep(1.0)
        yield Fibonacci.Result(sequence=[0, 1])

    node.create_service(AddTwoInts, "add", add)
    node.create_service(AddTwoInts, "slow", slow)
    node.create_action_server(Fibonacci, "fibonacci", fibonacci)
    print("ready", flush=True)
    await anyio.sleep_forever()


async def main(role: str, endpoint: str, lease_ms: int | None) -> None:
    options: dict[str, Any] = {"connect": [endpoint], "listen": ["tcp/127.0.0.1:0"]}
    if lease_ms:
        options["lease_ms"] = lease_ms
    run = {"talker": talker, "listener": listener, "server": server}[role]
    with anyio.move_on_after(LIFETIME):
        async with Context("zenoh", **options) as ctx, Node(role, context=ctx) as node:
            await run(node)


if __name__ == "__main__":
    lease = int(sys.argv[3]) if len(sys.argv) > 3 else None
    anyio.run(main, sys.argv[1], sys.argv[2], lease)
