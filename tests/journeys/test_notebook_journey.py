"""A notebook user, in a real Jupyter kernel: the cell that makes the only node is run five
times, a node made in a later cell talks to it, and after ``aclose()`` no task is left.

Covers the single-node case that ``examples/notebook.ipynb`` cannot (a second node always runs
there), on the memory transport and on Zenoh through a loopback router."""

from __future__ import annotations

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

SETUP = """\
import asyncio
import aiorobo
from aiorobo import Node
from interfaces.std_msgs.msg import String

def node_tasks():
    return sorted(t.get_name() for t in asyncio.all_tasks() if t.get_name().startswith("node "))
"""
ONLY_NODE = 'node = await Node("nb").start()\nprint(node.running, node.context.closed)'
LATER_CELL = """\
talker = await Node("talker").start()
print("same context:", talker.context is node.context)
sub = node.create_subscription(String, "chatter")
pub = talker.create_publisher(String, "chatter")
await pub.wait_for_subscribers(1, timeout=20)
await sub.wait_for_publishers(1, timeout=20)
await pub.publish(String(data="from a later cell"))
print((await sub.receive()).data)
print("tasks:", node_tasks())
"""
CLOSE = """\
await talker.aclose()
await node.aclose()
await asyncio.sleep(0)
print("left:", node_tasks())
"""
RERUNS = 5


def zenoh_override(endpoint: str) -> str:
    """``ZENOH_CONFIG_OVERRIDE`` for a peer of the router at ``endpoint``: loopback only,
    multicast scouting off."""
    return ";".join(
        [
            f'connect/endpoints=["{endpoint}"]',
            'listen/endpoints=["tcp/127.0.0.1:0"]',
            "scouting/multicast/enabled=false",
        ]
    )


def _run(kernel_name: str) -> list[str]:
    cells = [SETUP, *[ONLY_NODE] * RERUNS, LATER_CELL, CLOSE]
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    nbclient.NotebookClient(nb, timeout=60, kernel_name=kernel_name).execute()
    outputs = []
    for cell in nb.cells:
        text = "".join(
            o.get("text", "") or f"{o.get('ename')}: {o.get('evalue')}" for o in cell.outputs
        )
        outputs.append(text.strip())
    return outputs


def _check(outputs: list[str]) -> None:
    for rerun in outputs[1 : 1 + RERUNS]:
        assert rerun.splitlines()[-1] == "True False", outputs  # running, context open
    later = outputs[1 + RERUNS].splitlines()
    assert later[0] == "same context: True"
    assert later[1] == "from a later cell"
    assert later[2] == "tasks: ['node /nb', 'node /talker']"  # one host task per live node
    assert outputs[-1] == "left: []"


def test_rerun_single_node_cell_on_memory(
    kernel_name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("AIOROBO_TRANSPORT", raising=False)
    _check(_run(kernel_name))


def test_rerun_single_node_cell_on_zenoh(
    kernel_name: str, zenoh_router: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("AIOROBO_TRANSPORT", "zenoh")
    monkeypatch.setenv("ZENOH_CONFIG_OVERRIDE", zenoh_override(zenoh_router))
    _check(_run(kernel_name))
