"""The aiorobo half of the live ROS 2 tests: ``python aiorobo_side.py ROLE``.

Roles: ``listener`` (prints 3 messages of /chatter and who publishes them), ``talker``
(publishes "aiorobo N" on /chatter every 50 ms for 30 s), ``server`` (AddTwoInts on
/add_two_ints for 30 s), ``client`` (calls /add_two_ints 2+3 and prints the sum),
``action_server`` / ``action_client`` (example_interfaces/action/Fibonacci, order 6). It uses the
environment's DDS settings (the namespace's loopback-only CYCLONEDDS_URI, domain 42).
"""

from __future__ import annotations

import sys

import anyio

from aiorobo import Context, Node
from interfaces.example_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String


async def listener(node: Node) -> None:
    sub = node.create_subscription(String, "chatter", qos=10)
    with anyio.fail_after(30):
        for _ in range(3):
            print("GOT", (await sub.receive()).data, flush=True)
        while True:
            pubs = node.graph.publishers("/chatter")
            if pubs and not pubs[0].node_name.startswith("_NODE"):
                break
            await anyio.sleep(0.05)
    print("PUBLISHER_NODE", pubs[0].node_fqn, pubs[0].type_hash, flush=True)


async def talker(node: Node) -> None:
    pub = node.create_publisher(String, "chatter", qos=10)
    print("READY", flush=True)
    with anyio.move_on_after(30):
        n = 0
        async for _ in node.rate(20.0):
            await pub.publish(String(data=f"aiorobo {n}"))
            n += 1


async def server(node: Node) -> None:
    async def add(request: AddTwoInts.Request) -> AddTwoInts.Response:
        print("SERVED", request.a, request.b, flush=True)
        return AddTwoInts.Response(sum=request.a + request.b)

    node.create_service(AddTwoInts, "add_two_ints", add)
    print("READY", flush=True)
    await anyio.sleep(30)


async def client(node: Node) -> None:
    client = node.create_client(AddTwoInts, "add_two_ints")
    with anyio.fail_after(30):
        assert await client.wait_for_service(timeout=30)
        response = await client.call(AddTwoInts.Request(a=2, b=3), timeout=10)
    print("SUM", response.sum, flush=True)


async def action_client(node: Node) -> None:
    action = node.create_action_client(Fibonacci, "fibonacci")
    with anyio.fail_after(40):
        assert await action.wait_for_server(timeout=30)
        async with action.send_goal(Fibonacci.Goal(order=6)) as goal:
            feedback = [list(f.sequence) async for f in goal]
            result = await goal.result()
    print("RESULT", result.sequence.tolist(), flush=True)
    print("FEEDBACK", len(feedback) > 0, flush=True)


async def action_server(node: Node) -> None:
    async def fibonacci(goal: Fibonacci.Goal):  # type: ignore[no-untyped-def]
        seq = [0, 1]
        for i in range(1, goal.order):
            seq.append(seq[i] + seq[i - 1])
            yield Fibonacci.Feedback(sequence=seq)
            await anyio.sleep(0.05)
        print("EXECUTED", goal.order, flush=True)
        yield Fibonacci.Result(sequence=seq)

    node.create_action_server(Fibonacci, "fibonacci", fibonacci)
    print("READY", flush=True)
    await anyio.sleep(30)


async def main(role: str) -> None:
    async with Context("dds") as ctx, Node(f"aiorobo_{role}", context=ctx) as node:
        roles = {"listener": listener, "talker": talker, "server": server, "client": client,
                 "action_client": action_client, "action_server": action_server}  # fmt: skip
        await roles[role](node)


if __name__ == "__main__":
    anyio.run(main, sys.argv[1])
