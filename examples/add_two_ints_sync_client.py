"""Synchronous service client (the ROS 2 Topics-Services-Actions chapter's AdditionClient) with
aiorobo.blocking.

No ``async``: ``open_node`` runs the node on a background event loop, and ``client.call``
blocks until the answer (or the timeout). The server runs in the same script here; with
``--zenoh`` and ``--no-server`` it can be a separate process.

    python examples/add_two_ints_sync_client.py 5 7
"""

from __future__ import annotations

from _example import context, parser

from aiorobo import blocking
from interfaces.example_interfaces.srv import AddTwoInts


def main() -> None:
    p = parser(__doc__)
    p.add_argument("a", type=int, nargs="?", default=5)
    p.add_argument("b", type=int, nargs="?", default=7)
    p.add_argument("--no-server", action="store_true", help="use a server started elsewhere")
    args = p.parse_args()
    ctx = context(args)
    with blocking.open_node("addition_client", context=ctx) as node:
        if not args.no_server:
            node.create_service(
                AddTwoInts, "add_two_ints", lambda r: AddTwoInts.Response(sum=r.a + r.b)
            )
        client = node.create_client(AddTwoInts, "add_two_ints")
        while not client.wait_for_service(timeout=1.0):
            print("Waiting for service...", flush=True)
        response = client.call(AddTwoInts.Request(a=args.a, b=args.b), timeout=2.0)
        print(f"Result: {response.sum}", flush=True)
    blocking.run(ctx.aclose)


if __name__ == "__main__":
    main()
