"""An aiorobo node in its own process for the cross-process DDS tests:
``python aiorobo_peer.py ROLE DOMAIN``. Roles: ``talker`` (String "aiorobo N" on /chatter every
20 ms), ``server`` (AddTwoInts on /add_two_ints; a = -1 never answers), ``action_server``
(Fibonacci on /fibonacci). Loopback-only configuration, a 1 s participant lease; prints
READY once its endpoints exist, then runs until killed."""

from __future__ import annotations

import sys

import anyio

from aiorobo import Context, Node
from aiorobo.transport.dds import loopback_config
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String


async def main(role: str, domain: int) -> None:
    config = loopback_config(lease=1.0)
    context = Context("dds", config=config, domain_id=domain, discovery_range="SYSTEM_DEFAULT")
    async with context, Node(f"peer_{role}", context=context) as node:
        if role == "talker":
            pub = node.create_publisher(String, "chatter", qos=10)
            print("READY", flush=True)
            n = 0
            async for _ in node.rate(50.0):
                await pub.publish(String(data=f"aiorobo {n}"))
                n += 1
        elif role == "server":

            async def add(request: AddTwoInts.Request) -> AddTwoInts.Response:
                if request.a == -1:
                    print("HOLDING", flush=True)
                    await anyio.sleep_forever()
                return AddTwoInts.Response(sum=request.a + request.b)

            node.create_service(AddTwoInts, "add_two_ints", add)
        elif role == "action_server":

            async def fibonacci(goal: Fibonacci.Goal):  # type: ignore[no-untyped-def]
                seq = [0, 1]
                for i in range(1, goal.order):
                    seq.append(seq[i] + seq[i - 1])
                    yield Fibonacci.Feedback(partial_sequence=seq)
                    await anyio.sleep(0.01)
                yield Fibonacci.Result(sequence=seq)

            node.create_action_server(Fibonacci, "fibonacci", fibonacci)
        print("READY", flush=True)
        await anyio.sleep_forever()


if __name__ == "__main__":
    anyio.run(main, sys.argv[1], int(sys.argv[2]))
