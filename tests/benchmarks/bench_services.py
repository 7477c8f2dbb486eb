"""Sequential service round trips per second: aiorobo (memory transport) against a raw
request/response pair of anyio memory object streams between two tasks, in the same run.

Run: ``python tests/benchmarks/bench_services.py [--backend trio] [-n 20000]``.
Target: aiorobo >= 0.5x the raw pair.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import anyio

from aiorobo import Context, Node
from interfaces.example_interfaces.srv import AddTwoInts


async def raw_pair(n: int) -> float:
    """Round trips per second through two anyio memory object streams (request, reply)."""
    req_send, req_recv = anyio.create_memory_object_stream[Any](1)
    rep_send, rep_recv = anyio.create_memory_object_stream[Any](1)

    async def server() -> None:
        async for request in req_recv:
            await rep_send.send(AddTwoInts.Response(sum=request.a + request.b))

    async with anyio.create_task_group() as tg:
        tg.start_soon(server)
        request = AddTwoInts.Request(a=1, b=2)
        start = time.perf_counter()
        for _ in range(n):
            await req_send.send(request)
            await rep_recv.receive()
        elapsed = time.perf_counter() - start
        tg.cancel_scope.cancel()
    return n / elapsed


async def aiorobo_calls(n: int, transport: str) -> float:
    """Round trips per second through ``client.call`` and an async handler."""

    async def add(request: Any) -> Any:
        return AddTwoInts.Response(sum=request.a + request.b)

    async with (
        Context(transport=transport) as ctx,
        Node("server", context=ctx) as server,
        Node("client", context=ctx) as client,
    ):
        server.create_service(AddTwoInts, "add", add)
        cli = client.create_client(AddTwoInts, "add")
        request = AddTwoInts.Request(a=1, b=2)
        await cli.call(request)
        start = time.perf_counter()
        for _ in range(n):
            await cli.call(request, timeout=5.0)
        elapsed = time.perf_counter() - start
    return n / elapsed


async def main(n: int) -> None:
    await raw_pair(n // 10)  # warm up
    raw = await raw_pair(n)
    ours = await aiorobo_calls(n, "memory")
    cdr = await aiorobo_calls(n // 4, "memory+cdr")
    print(f"raw anyio stream pair : {raw:>10,.0f} round trips/s")
    print(f"aiorobo memory        : {ours:>10,.0f} round trips/s  ratio {ours / raw:.2f}x")
    print(f"aiorobo memory+cdr    : {cdr:>10,.0f} round trips/s  ratio {cdr / raw:.2f}x")
    print("target: aiorobo memory >= 0.5x the raw pair")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--backend", default="asyncio", choices=["asyncio", "trio"])
    parser.add_argument("-n", type=int, default=20_000)
    args = parser.parse_args()
    anyio.run(main, args.n, backend=args.backend)
