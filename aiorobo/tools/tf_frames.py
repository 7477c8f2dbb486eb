"""The view_frames picture: the transform tree with each link's broadcaster, average rate,
buffer length and stamps, as DOT, Mermaid, SVG or PNG (drawn like ``aiorobo graph``: the same
font, the same Graphviz call for SVG/PNG).

:func:`frames_picture` reads a :class:`~aiorobo.tf.BufferCore`'s frames table;
:func:`to_dot` and :func:`to_mermaid` are pure text; :func:`render` runs Graphviz for SVG/PNG.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from aiorobo.tf import BufferCore
from aiorobo.tools.graph_render import FORMATS, dot_quote, mermaid_label, render_dot

__all__ = ["FORMATS", "FramesPicture", "frames_picture", "render", "to_dot", "to_mermaid"]

_NS = 1_000_000_000


@dataclass(slots=True)
class FramesPicture:
    """Frames, and one edge per child frame: ``(parent, child, label lines)``."""

    frames: list[str] = field(default_factory=list)
    edges: list[tuple[str, str, list[str]]] = field(default_factory=list)
    recorded_at: int = 0  # ns; 0 when unknown


def _seconds(ns: int) -> str:
    sec, nsec = divmod(ns, _NS)
    return f"{sec}.{nsec // 1000:06d}"


def frames_picture(buffer: BufferCore, recorded_at: int = 0) -> FramesPicture:
    """The tree stored in ``buffer`` (every frame seen; an edge per child with data)."""
    picture = FramesPicture(frames=sorted(buffer.frame_names()), recorded_at=recorded_at)
    for row in sorted(buffer.frames_table(), key=lambda r: (r["parent"], r["frame"])):
        label = [
            f"Broadcaster: {row['broadcaster']}",
            "Static" if row["static"] else f"Average rate: {row['rate']:.3f} Hz",
            f"Most recent transform: {_seconds(row['most_recent_transform'])}",
        ]
        if not row["static"]:
            label.append(f"Buffer length: {row['buffer_length']:.3f} s")
        picture.edges.append((row["parent"], row["frame"], label))
    return picture


def to_dot(picture: FramesPicture) -> str:
    """Graphviz DOT: frames as ellipses, parent above child, the link's facts on the edge."""
    lines = ["digraph frames {", '  node [fontname="Helvetica"];', '  edge [fontname="Helvetica"];']
    if not picture.frames:
        lines.append('  "no tf data received" [shape=plaintext];')
    for frame in picture.frames:
        lines.append(f"  {dot_quote(frame)} [shape=ellipse];")
    for parent, child, label in picture.edges:
        text = "\\n".join(item.replace("\\", "\\\\").replace('"', '\\"') for item in label)
        lines.append(f'  {dot_quote(parent)} -> {dot_quote(child)} [label="{text}"];')
    if picture.recorded_at:
        lines.append(
            f'  legend [shape=plaintext, label="Recorded at time: '
            f'{_seconds(picture.recorded_at)}"];'
        )
    lines.append("}")
    return "\n".join(lines) + "\n"


def to_mermaid(picture: FramesPicture) -> str:
    """A Mermaid flowchart, top-down (renders in GitHub Markdown)."""
    ids = {frame: f"f{i}" for i, frame in enumerate(picture.frames)}

    label = mermaid_label
    lines = ["flowchart TD"]
    for frame, ident in ids.items():
        lines.append(f'  {ident}(["{label(frame)}"])')
    for parent, child, facts in picture.edges:
        text = "<br/>".join(label(item) for item in facts)
        lines.append(f'  {ids[parent]} -->|"{text}"| {ids[child]}')
    return "\n".join(lines) + "\n"


def render(picture: FramesPicture, fmt: str, *, dot_binary: str | None = None) -> bytes:
    """The picture in ``fmt`` (``dot``, ``mermaid``, ``svg`` or ``png``) as bytes."""
    if fmt == "dot":
        return to_dot(picture).encode()
    if fmt == "mermaid":
        return to_mermaid(picture).encode()
    return render_dot(to_dot(picture), fmt, what="frames", dot_binary=dot_binary)
