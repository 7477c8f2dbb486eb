"""Service server and asynchronous client (the ROS 2 Topics-Services-Actions chapter's
AdditionServer and AsyncClient).

The server's callback is an ``async def`` returning the response; the client's
``call_async`` + done-callback becomes one ``await client.call(...)`` with a timeout, and
several calls run concurrently in a task group.

    python examples/add_two_ints.py --requests 3
"""

from __future__ import annotations

import anyio
from _example import context, parser

from aiorobo import AioroboError, Context, Node
from interfaces.example_interfaces.srv import AddTwoInts


def addition_server(ctx: Context) -> Node:
    node = Node("addition_server", context=ctx)

    @node.service(AddTwoInts, "add_two_ints")
    async def add_callback(request):  # type: ignore[no-untyped-def]
        response = AddTwoInts.Response(sum=request.a + request.b)
        node.logger.info("Request: %d + %d = %d", request.a, request.b, response.sum)
        return response

    return node


async def main() -> None:
    p = parser(__doc__)
    p.add_argument("--requests", type=int, default=3)
    args = p.parse_args()
    async with context(args) as ctx:  # noqa: SIM117 - the nodes need the context
        async with addition_server(ctx), Node("async_client", context=ctx) as node:
            node.logger.info("Addition service ready")
            client = node.create_client(AddTwoInts, "add_two_ints")
            if not await client.wait_for_service(timeout=5.0):
                raise SystemExit("no add_two_ints server")

            async def send_request(a: int, b: int) -> None:
                try:
                    response = await client.call(AddTwoInts.Request(a=a, b=b), timeout=2.0)
                except AioroboError as exc:
                    node.logger.error("Service call failed: %s", exc)
                else:
                    node.logger.info("Got result: %d", response.sum)

            async with anyio.create_task_group() as tg:
                for i in range(args.requests):
                    tg.start_soon(send_request, i, 10 * i)


if __name__ == "__main__":
    anyio.run(main)
