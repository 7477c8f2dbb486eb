"""Every fenced Python snippet of README.md and docs/ marked runnable runs as written, so that
the documentation cannot rot.

A snippet's info string says how it runs, as a user would paste it:

- ```` ```python runnable ````: a script; it must exit 0;
- ```` ```python runnable async ````: top-level ``await``/``async with``, as in a notebook cell;
  it runs inside ``async def main()`` under ``anyio.run``;
- ```` ```python runnable pytest ````: a test file, run by pytest (the plugin's fixtures work);
- ```` ```python runnable sigint ````: a script that runs until Ctrl-C; it gets SIGINT once it
  printed its first line, and must then exit 0.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SOURCES = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
FENCE = re.compile(r"^```python runnable ?(?P<mode>[a-z]*)\n(?P<code>.*?)^```$", re.M | re.S)
MODES = ("", "async", "pytest", "sigint")
TIMEOUT = 90


@dataclass(frozen=True)
class Snippet:
    path: Path
    line: int
    mode: str
    code: str

    @property
    def id(self) -> str:
        return f"{self.path.relative_to(REPO)}:{self.line}"


def _snippets() -> list[Snippet]:
    found = []
    for path in SOURCES:
        text = path.read_text()
        for match in FENCE.finditer(text):
            line = text.count("\n", 0, match.start()) + 1
            found.append(Snippet(path, line, match["mode"], match["code"]))
    return found


SNIPPETS = _snippets()


def _env() -> dict[str, str]:
    env = dict(os.environ, PYTHONUNBUFFERED="1", PYTHONPATH=str(REPO))
    env.pop("AIOROBO_TRANSPORT", None)
    return env


def test_there_are_runnable_snippets_in_known_modes() -> None:
    assert len(SNIPPETS) >= 4
    assert {s.mode for s in SNIPPETS} <= set(MODES)


@pytest.mark.parametrize("snippet", SNIPPETS, ids=lambda s: s.id)
def test_snippet_runs(snippet: Snippet, tmp_path: Path) -> None:
    where = f"{snippet.id} ({snippet.mode or 'script'})"
    if snippet.mode == "pytest":
        target = tmp_path / "test_snippet.py"
        target.write_text(snippet.code)
        command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(target)]
    else:
        code = snippet.code
        if snippet.mode == "async":
            body = textwrap.indent(code, "    ")
            code = f"import anyio\n\n\nasync def main():\n{body}\n\nanyio.run(main)\n"
        target = tmp_path / "snippet.py"
        target.write_text(code)
        command = [sys.executable, str(target)]
    if snippet.mode == "sigint":
        _run_until_interrupted(command, tmp_path, where)
        return
    done = subprocess.run(
        command, cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=TIMEOUT
    )
    assert done.returncode == 0, f"{where} failed:\n{done.stdout}\n{done.stderr}"


def _run_until_interrupted(command: list[str], cwd: Path, where: str) -> None:
    process = subprocess.Popen(
        command, cwd=cwd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    try:
        assert process.stdout is not None
        first = process.stdout.readline()
        assert first, f"{where} printed nothing before it ended"
        process.send_signal(signal.SIGINT)
        rest, _ = process.communicate(timeout=TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 0, f"{where} did not stop cleanly on SIGINT:\n{first}{rest}"
