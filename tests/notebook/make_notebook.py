"""Write examples/notebook.ipynb from the cells below (run it after editing them):
``python tests/notebook/make_notebook.py [--execute]`` (``--execute`` stores the outputs)."""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "notebook.ipynb"

CELLS: list[tuple[str, str]] = [
    (
        "md",
        """# aiorobo in a notebook

Top-level `await` works in Jupyter: `node = await Node("name").start()` runs a node in the
background of the notebook's event loop, with no spin thread, until `await node.aclose()`.
Everything here runs on the in-memory transport of the notebook's default context.""",
    ),
    (
        "code",
        """import asyncio

import anyio

from aiorobo import Node
from interfaces.action_tutorials_interfaces.action import Fibonacci
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_msgs.msg import String""",
    ),
    (
        "md",
        """## Topics

A publisher and a subscription; messages print as compact, readable reprs.""",
    ),
    (
        "code",
        """talker = await Node("talker").start()
listener = await Node("listener").start()
pub = talker.create_publisher(String, "chatter")
sub = listener.create_subscription(String, "chatter")
await pub.publish(String(data="hello from the notebook"))
await sub.receive()""",
    ),
    (
        "md",
        """## Re-running a cell

Running a cell that creates a node with the same name again replaces the old node: it is
closed (its endpoints and its task go) and the new one takes its place. Here the cell's body
runs twice to show it.""",
    ),
    (
        "code",
        """for _attempt in range(2):
    talker = await Node("talker").start()
    pub = talker.create_publisher(String, "chatter")
node_tasks = sorted(t.get_name() for t in asyncio.all_tasks() if t.get_name().startswith("node "))
print("nodes:", [n.fqn for n in talker.context.nodes])
print("node tasks:", node_tasks)
print("publishers on /chatter:", sub.publisher_count)""",
    ),
    ("md", """## Services"""),
    (
        "code",
        """async def add(request):
    return AddTwoInts.Response(sum=request.a + request.b)


server = await Node("adder").start()
server.create_service(AddTwoInts, "add_two_ints", add)
client = talker.create_client(AddTwoInts, "add_two_ints")
await client.call(AddTwoInts.Request(a=2, b=3), timeout=1.0)""",
    ),
    (
        "md",
        """## Actions

The server is an async generator; the client gets a goal handle that is an async iterator of
feedback, with an awaitable result.""",
    ),
    (
        "code",
        """async def fibonacci(goal):
    seq = [0, 1]
    for i in range(1, goal.order):
        seq.append(seq[i] + seq[i - 1])
        yield Fibonacci.Feedback(partial_sequence=seq)
        await anyio.sleep(0.01)
    yield Fibonacci.Result(sequence=seq)


server.create_action_server(Fibonacci, "fibonacci", fibonacci)
action = talker.create_action_client(Fibonacci, "fibonacci")
goal = await action.send_goal(Fibonacci.Goal(order=5))
async for feedback in goal:
    print(repr(feedback))
await goal.result()""",
    ),
    (
        "md",
        """## Cleaning up

Closing the last node also closes the default context.""",
    ),
    (
        "code",
        """context = talker.context
for node in (talker, listener, server):
    await node.aclose()
print("nodes left:", context.nodes, "- context closed:", context.closed)""",
    ),
]


def build() -> nbformat.NotebookNode:
    nb = new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nb.cells = [
        new_markdown_cell(src) if kind == "md" else new_code_cell(src) for kind, src in CELLS
    ]
    return nb  # type: ignore[no-any-return]


def main() -> None:
    nb = build()
    if "--execute" in sys.argv:
        from nbclient import NotebookClient

        NotebookClient(nb, timeout=60, kernel_name="python3").execute()
    nbformat.write(nb, NOTEBOOK)
    print(f"wrote {NOTEBOOK}")


if __name__ == "__main__":
    main()
