"""`aiorobo graph`: the rqt_graph picture of nodes and topics (DOT, Mermaid, SVG, PNG)."""

from __future__ import annotations

import sys

import typer

from aiorobo.cli._common import fail, introspection_node, run_command
from aiorobo.cli._shared import settle


def graph(
    fmt: str = typer.Option("dot", "--format", "-f", help="dot, mermaid, svg or png."),
    output: str = typer.Option(None, "--output", "-o", help="Write to this file (else stdout)."),
    include_hidden: bool = typer.Option(
        False, "-a", "--all", help="Include hidden nodes and /rosout, /parameter_events."
    ),
) -> None:
    """Draw the graph: nodes (ellipses) and the topics (boxes) between them.

    SVG and PNG need Graphviz's `dot` (apt-get install graphviz); DOT and Mermaid do not.

    Example: aiorobo graph --format svg -o graph.svg
    """
    from aiorobo.tools.graph_render import FORMATS, render, snapshot

    if fmt not in FORMATS:
        fail(f"unknown format {fmt!r}: choose one of {', '.join(FORMATS)}")

    async def main() -> bytes:
        async with introspection_node() as node:
            await settle(node)
            return render(snapshot(node, include_hidden=include_hidden), fmt)

    data = run_command(main)
    if output:
        with open(output, "wb") as file:
            file.write(data)
    elif fmt == "png" and sys.stdout.isatty():
        fail("PNG is binary: write it to a file with -o graph.png")
    else:
        sys.stdout.buffer.write(data)
        sys.stdout.flush()
