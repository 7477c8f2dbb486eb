"""examples/notebook.ipynb runs top to bottom in a Jupyter kernel (nbclient) and shows what it
should: readable messages, a re-created node replacing the old one, services and actions."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

from tests.notebook.make_notebook import NOTEBOOK, build  # noqa: E402

KERNEL = "aiorobo-test"


@pytest.fixture
def kernel_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A kernelspec that runs this interpreter (works in any fresh venv with ipykernel)."""
    spec = tmp_path / "kernels" / KERNEL
    spec.mkdir(parents=True)
    argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    (spec / "kernel.json").write_text(
        json.dumps({"argv": argv, "display_name": "aiorobo test", "language": "python"})
    )
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path))
    return KERNEL


def _outputs(cell: dict[str, Any], stream: str = "stdout") -> str:
    parts = []
    for out in cell["outputs"]:
        if out["output_type"] == "stream" and out["name"] == stream:
            parts.append(out["text"])
        elif out["output_type"] == "execute_result":
            parts.append(out["data"]["text/plain"])
        elif out["output_type"] == "error":
            parts.append(f"{out['ename']}: {out['evalue']}")
    return "".join(parts).strip()


def test_committed_notebook_is_current() -> None:
    committed = nbformat.read(NOTEBOOK, as_version=4)
    sources = [c.source for c in committed.cells]
    assert sources == [c.source for c in build().cells], (
        "examples/notebook.ipynb is out of date: run tests/notebook/make_notebook.py --execute"
    )


def test_notebook_executes_with_readable_outputs(kernel_name: str) -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(nb, timeout=60, kernel_name=kernel_name).execute()
    code = [_outputs(c) for c in nb.cells if c.cell_type == "code"]
    assert code[1] == "String(data='hello from the notebook')"
    assert code[2] == (
        "nodes: ['/listener', '/talker']\n"
        "node tasks: ['node /listener', 'node /talker']\n"
        "publishers on /chatter: 1"
    )  # the first /talker was closed: one node, one task, one publisher
    replaced = _outputs([c for c in nb.cells if c.cell_type == "code"][2], "stderr")
    assert "a node named /talker already runs in this context: closing the old one" in replaced
    assert code[3] == "AddTwoInts_Response(sum=5)"
    assert code[4].splitlines() == [
        "Fibonacci_Feedback(partial_sequence=array([0, 1, 1], dtype=int32))",
        "Fibonacci_Feedback(partial_sequence=array([0, 1, 1, 2], dtype=int32))",
        "Fibonacci_Feedback(partial_sequence=array([0, 1, 1, 2, 3], dtype=int32))",
        "Fibonacci_Feedback(partial_sequence=array([0, 1, 1, 2, 3, 5], dtype=int32))",
        "Fibonacci_Result(sequence=array([0, 1, 1, 2, 3, 5], dtype=int32))",
    ]
    assert code[5] == "nodes left: [] - context closed: True"
