"""The other process of the Zenoh fault tests: ``fault_peer.py ENDPOINT``.

A node ``/controller`` on a fault plane over Zenoh (loopback only): it publishes String on
``/status`` at 20 Hz (printing ``published N`` every fifth), serves AddTwoInts on ``/add``, and
prints ``planner gone`` / ``planner back`` when the graph it sees loses or regains the
endpoints of ``/planner``. Commands on stdin, one per line: ``partition`` and ``heal`` apply
and lift a partition between ``/controller`` and ``/planner`` on this side. Prints ``ready``
once started; exits on ``quit``, at the end of stdin, or after 60 s.
"""

from __future__ import annotations

import sys
from typing import Any

import anyio

from aiorobo import Node
from aiorobo.graph import GraphEvent, GraphEventKind
from aiorobo.testing import FaultRule, Faults
from aiorobo.testing.zenoh_router import zenoh_options
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String

LIFETIME = 60.0


async def main(endpoint: str) -> None:
    async with Faults(**zenoh_options(endpoint)) as faults:
        ctx = faults.context()
        async with ctx, Node("controller", context=ctx) as node, anyio.create_task_group() as tg:
            planner_endpoints: set[bytes] = set()

            def watch(event: GraphEvent) -> None:
                info = event.endpoint
                if info is None or info.node_fqn != "/planner":
                    return
                before = bool(planner_endpoints)
                if event.kind is GraphEventKind.ENDPOINT_ADDED:
                    planner_endpoints.add(info.gid)
                else:
                    planner_endpoints.discard(info.gid)
                if before != bool(planner_endpoints):
                    print("planner back" if planner_endpoints else "planner gone", flush=True)

            node.graph.add_listener(watch)

            async def add(request: Any) -> Any:
                return AddTwoInts.Response(sum=request.a + request.b)

            node.create_service(AddTwoInts, "/add", add)
            status = node.create_publisher(String, "/status", qos=10)

            async def publish() -> None:
                async for n in node.rate(20.0):
                    await status.publish(String(data=str(n)))
                    if n % 5 == 4:
                        print(f"published {n + 1}", flush=True)

            async def commands() -> None:
                partition: FaultRule | None = None
                async for line in _lines():
                    if line == "partition":
                        partition = faults.partition({"/controller"}, {"/planner"})
                        print("partitioned", flush=True)
                    elif line == "heal" and partition is not None:
                        partition.remove()
                        print("healed", flush=True)
                    elif line == "quit":
                        break
                tg.cancel_scope.cancel()

            tg.start_soon(publish)
            tg.start_soon(commands)
            print("ready", flush=True)
            with anyio.move_on_after(LIFETIME):
                await anyio.sleep_forever()
            tg.cancel_scope.cancel()


async def _lines() -> Any:
    while True:
        line = await anyio.to_thread.run_sync(sys.stdin.readline, abandon_on_cancel=True)
        if not line:
            return
        yield line.strip()


if __name__ == "__main__":
    anyio.run(main, sys.argv[1])
