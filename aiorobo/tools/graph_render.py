"""The rqt_graph picture: nodes and the topics between them, as DOT, Mermaid, SVG or PNG.

:func:`snapshot` reads a node's view of the graph into a :class:`GraphPicture`; ``to_dot`` and
``to_mermaid`` are pure text; :func:`render` runs Graphviz's ``dot`` binary (apt package
``graphviz``) for SVG and PNG.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from aiorobo import AioroboError, GraphvizMissing

if TYPE_CHECKING:
    from aiorobo import Node

__all__ = [
    "FORMATS",
    "GraphPicture",
    "GraphvizMissing",
    "dot_quote",
    "hidden_name",
    "mermaid_label",
    "render",
    "render_dot",
    "snapshot",
    "to_dot",
    "to_mermaid",
]

FORMATS = ("dot", "mermaid", "svg", "png")
#: topics every node has; left out of the picture unless asked for (as rqt_graph does)
DEBUG_TOPICS = frozenset({"/rosout", "/parameter_events"})


def hidden_name(name: str) -> bool:
    """True for names with a part starting with ``_`` (hidden in ROS 2: CLI nodes,
    action internals)."""
    return any(part.startswith("_") for part in name.split("/"))


@dataclass(slots=True)
class GraphPicture:
    """What the picture shows: node names, topic names (with types), and directed edges
    ``(publisher node, topic)`` / ``(topic, subscriber node)``."""

    nodes: list[str] = field(default_factory=list)
    topics: dict[str, list[str]] = field(default_factory=dict)
    edges: list[tuple[str, str]] = field(default_factory=list)


def snapshot(node: Node, *, include_hidden: bool = False) -> GraphPicture:
    """The current graph as ``node`` sees it (hidden nodes and debug topics left out unless
    ``include_hidden``)."""
    graph = node.graph

    def shown_node(fqn: str) -> bool:
        return include_hidden or not hidden_name(fqn)

    def shown_topic(topic: str) -> bool:
        return include_hidden or (topic not in DEBUG_TOPICS and not hidden_name(topic))

    picture = GraphPicture()
    picture.nodes = sorted({n.fqn for n in graph.nodes() if shown_node(n.fqn)})
    edges: set[tuple[str, str]] = set()
    for topic, types in graph.topic_names_and_types().items():
        if not shown_topic(topic):
            continue
        publishers = [e.node_fqn for e in graph.publishers(topic) if shown_node(e.node_fqn)]
        subscribers = [e.node_fqn for e in graph.subscriptions(topic) if shown_node(e.node_fqn)]
        if not publishers and not subscribers:
            continue
        picture.topics[topic] = types
        edges.update((fqn, topic) for fqn in publishers)
        edges.update((topic, fqn) for fqn in subscribers)
    picture.edges = sorted(edges)
    for fqn in {a for a, _ in edges} | {b for _, b in edges}:
        if fqn not in picture.topics and fqn not in picture.nodes:
            picture.nodes.append(fqn)
    picture.nodes.sort()
    return picture


def dot_quote(text: str) -> str:
    """``text`` as a double-quoted DOT string."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def mermaid_label(text: str) -> str:
    """``text`` made safe inside a quoted Mermaid label."""
    return text.replace('"', "#quot;")


def render_dot(dot: str, fmt: str, *, what: str, dot_binary: str | None = None) -> bytes:
    """The DOT text ``dot`` drawn by Graphviz's ``dot`` as ``fmt`` (``svg`` or ``png``).

    ``what`` names the picture in errors (``graph``, ``frames``). GraphvizMissing when the
    binary is not installed; AioroboError when it fails.
    """
    if fmt not in FORMATS or fmt in ("dot", "mermaid"):
        raise ValueError(f"unknown {what} format {fmt!r}: choose one of {', '.join(FORMATS)}")
    binary = dot_binary or shutil.which("dot")
    if binary is None:
        raise GraphvizMissing(
            f"--format {fmt} needs Graphviz's `dot` (apt-get install graphviz); "
            "--format dot and --format mermaid work without it"
        )
    result = subprocess.run(
        [binary, f"-T{fmt}"], input=dot.encode(), capture_output=True, timeout=60
    )
    if result.returncode != 0:
        raise AioroboError(f"dot failed: {result.stderr.decode(errors='replace').strip()}")
    return result.stdout


def to_dot(picture: GraphPicture) -> str:
    """Graphviz DOT: nodes as ellipses, topics as boxes, left to right."""
    lines = [
        "digraph aiorobo {",
        "  rankdir=LR;",
        '  node [fontname="Helvetica"];',
    ]
    for name in picture.nodes:
        lines.append(f"  {dot_quote('n:' + name)} [label={dot_quote(name)}, shape=ellipse];")
    for topic, types in picture.topics.items():
        label = topic + ("\\n" + ", ".join(types) if types else "")
        lines.append(
            f"  {dot_quote('t:' + topic)} [label={dot_quote(topic)}, shape=box, "
            f"tooltip={dot_quote(label.replace(chr(92) + 'n', ' '))}];"
        )
    for source, target in picture.edges:
        a = ("t:" if source in picture.topics else "n:") + source
        b = ("t:" if target in picture.topics else "n:") + target
        lines.append(f"  {dot_quote(a)} -> {dot_quote(b)};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def to_mermaid(picture: GraphPicture) -> str:
    """A Mermaid flowchart (renders in GitHub Markdown): nodes round, topics square."""
    ids: dict[str, str] = {}

    def ident(key: str) -> str:
        if key not in ids:
            ids[key] = f"{key[0]}{len(ids)}"
        return ids[key]

    label = mermaid_label
    lines = ["flowchart LR"]
    for name in picture.nodes:
        lines.append(f'  {ident("n" + name)}(["{label(name)}"])')
    for topic in picture.topics:
        lines.append(f'  {ident("t" + topic)}["{label(topic)}"]')
    for source, target in picture.edges:
        a = ident(("t" if source in picture.topics else "n") + source)
        b = ident(("t" if target in picture.topics else "n") + target)
        lines.append(f"  {a} --> {b}")
    return "\n".join(lines) + "\n"


def render(picture: GraphPicture, fmt: str, *, dot_binary: str | None = None) -> bytes:
    """The picture in ``fmt`` (``dot``, ``mermaid``, ``svg`` or ``png``) as bytes.

    SVG and PNG run Graphviz's ``dot``; GraphvizMissing if it is not installed.
    """
    if fmt == "dot":
        return to_dot(picture).encode()
    if fmt == "mermaid":
        return to_mermaid(picture).encode()
    return render_dot(to_dot(picture), fmt, what="graph", dot_binary=dot_binary)
