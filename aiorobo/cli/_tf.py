"""`aiorobo tf`: echo a transform (tf2_echo), draw the frames (view_frames), publish a static
transform (static_transform_publisher, with both of its argument orders)."""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from aiorobo.cli._common import (
    CliError,
    CliTimeout,
    fail,
    introspection_node,
    run_command,
    say,
    until_interrupted,
)

if TYPE_CHECKING:
    from aiorobo.tf import Pose7

tf_app = typer.Typer(help="Transforms: echo, frames, static.", no_args_is_help=True)

_EXTENSIONS = {
    ".svg": "svg",
    ".png": "png",
    ".dot": "dot",
    ".gv": "dot",
    ".mmd": "mermaid",
    ".mermaid": "mermaid",
    ".yaml": "yaml",
}


def register(app: typer.Typer) -> None:
    """Add ``aiorobo tf`` to the application."""
    app.add_typer(tf_app, name="tf")


def echo_lines(t: Any) -> list[str]:
    """What tf2_echo prints for one transform."""
    from aiorobo.tf import euler_from_quaternion, format_time, rotation_matrix

    v, q = t.transform.translation, t.transform.rotation
    rpy = euler_from_quaternion((q.x, q.y, q.z, q.w))
    stamp = t.header.stamp
    matrix = rotation_matrix((q.x, q.y, q.z, q.w))
    rows = [[*matrix[i], (v.x, v.y, v.z)[i]] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]]
    return [
        f"At time {format_time(stamp.sec * 1_000_000_000 + stamp.nanosec)}",
        f"- Translation: [{v.x:.3f}, {v.y:.3f}, {v.z:.3f}]",
        f"- Rotation: in Quaternion (xyzw) [{q.x:.3f}, {q.y:.3f}, {q.z:.3f}, {q.w:.3f}]",
        "- Rotation: in RPY (radian) [" + ", ".join(f"{a:.3f}" for a in rpy) + "]",
        "- Rotation: in RPY (degree) [" + ", ".join(f"{math.degrees(a):.3f}" for a in rpy) + "]",
        "- Matrix:",
        *("  " + " ".join(f"{value:6.3f}" for value in row) for row in rows),
    ]


@tf_app.command("echo")
def echo(
    target: str = typer.Argument(..., help="The frame to express the transform in."),
    source: str = typer.Argument(..., help="The frame whose pose is shown."),
    rate: float = typer.Option(1.0, "--rate", "-r", help="Prints per second."),
    count: int = typer.Option(0, "--count", "-n", help="Stop after this many (0: never)."),
    timeout: float = typer.Option(
        0.0, "--timeout", help="Give up (exit 1) when no transform came in this many seconds."
    ),
) -> None:
    """Print the transform from SOURCE to TARGET at a rate (as tf2_echo).

    Example: aiorobo tf echo odom base_link --rate 10
    """
    if not rate > 0:
        fail(f"--rate must be positive, not {rate}")

    async def main() -> None:
        from aiorobo.tf import Buffer, TransformError, TransformListener

        async with introspection_node() as node:
            buffer = Buffer(logger=node.logger)
            TransformListener(node, buffer)

            async def loop() -> None:
                printed = 0
                try:
                    await buffer.lookup_transform(target, source, None, timeout or 10**9)
                except TransformError as error:
                    raise CliTimeout(f"no transform {target} -> {source}: {error}") from None
                async for _ in node.rate(rate):
                    try:
                        t = buffer.lookup_transform_core(target, source)
                    except TransformError as error:
                        say(f"Waiting for transform {target} ->  {source}: {error}")
                        continue
                    print("\n".join(echo_lines(t)), flush=True)
                    printed += 1
                    if count and printed >= count:
                        return

            await until_interrupted(loop)

    run_command(main)


@tf_app.command("frames")
def frames(
    output: str = typer.Option(None, "--output", "-o", help="frames.svg|.png|.dot|.mmd|.yaml"),
    fmt: str = typer.Option(
        None, "--format", "-f", help="svg, png, dot, mermaid or yaml (default: from -o, or dot)."
    ),
    wait: float = typer.Option(5.0, "--wait", help="Seconds to listen to /tf before drawing."),
) -> None:
    """Listen to /tf and /tf_static, then draw the tree with each link's broadcaster, rate
    and latest stamp (as view_frames; drawn like `aiorobo graph`).

    SVG and PNG need Graphviz's `dot` (apt-get install graphviz).

    Example: aiorobo tf frames -o frames.svg
    """
    from aiorobo.tools.tf_frames import FORMATS

    chosen = fmt or (_EXTENSIONS.get(Path(output).suffix.lower()) if output else None) or "dot"
    if chosen not in (*FORMATS, "yaml"):
        fail(f"unknown format {chosen!r}: choose one of {', '.join((*FORMATS, 'yaml'))}")
    if wait < 0:
        fail(f"--wait must be 0 or more seconds, not {wait}")

    async def main() -> bytes:
        import anyio

        from aiorobo.tf import Buffer, TransformListener
        from aiorobo.tools.tf_frames import frames_picture, render

        async with introspection_node() as node:
            buffer = Buffer(logger=node.logger)
            TransformListener(node, buffer)
            await anyio.sleep(wait)
            now = node.clock.now_ns()
            if chosen == "yaml":
                return buffer.all_frames_as_yaml(now).encode()
            return render(frames_picture(buffer, now), chosen)

    data = run_command(main)
    if output:
        Path(output).write_bytes(data)
        say(f"wrote {output}")
    elif chosen == "png" and sys.stdout.isatty():
        fail("PNG is binary: write it to a file with -o frames.png")
    else:
        sys.stdout.buffer.write(data)
        sys.stdout.flush()


def _numbers(values: list[str]) -> list[float]:
    try:
        return [float(v) for v in values]
    except ValueError as error:
        raise CliError(f"not a number: {error}") from None


def static_transform(args: list[str], flags: dict[str, Any]) -> tuple[Pose7, str, str]:
    """``(pose, frame, child)`` from static_transform_publisher's arguments: the legacy
    positional forms ``x y z yaw pitch roll frame child`` and ``x y z qx qy qz qw frame child``,
    or the flags (``--x --y --z``, ``--roll --pitch --yaw`` or ``--qx --qy --qz --qw``,
    ``--frame-id --child-frame-id``)."""
    from aiorobo.tf import quaternion_from_euler

    if args:
        if any(v is not None for v in flags.values()):
            raise CliError("give either the positional form or the --flags, not both")
        if len(args) == 8:
            x, y, z, yaw, pitch, roll = _numbers(args[:6])
            qx, qy, qz, qw = quaternion_from_euler(roll, pitch, yaw)
            return (x, y, z, qx, qy, qz, qw), args[6], args[7]
        if len(args) == 9:
            values = _numbers(args[:7])
            return _normalized(values), args[7], args[8]
        raise CliError(
            f"{len(args)} arguments: give x y z yaw pitch roll frame_id child_frame_id (8) or "
            "x y z qx qy qz qw frame_id child_frame_id (9), or use the --flags"
        )
    frame, child = flags.pop("frame_id"), flags.pop("child_frame_id")
    if not frame or not child:
        raise CliError("--frame-id and --child-frame-id are required")
    get = {k: (v if v is not None else 0.0) for k, v in flags.items()}
    euler = any(flags[k] is not None for k in ("roll", "pitch", "yaw"))
    quaternion = any(flags[k] is not None for k in ("qx", "qy", "qz", "qw"))
    if euler and quaternion:
        raise CliError("give the rotation as --roll/--pitch/--yaw or as --qx/--qy/--qz/--qw")
    translation = (get["x"], get["y"], get["z"])
    if quaternion:
        qw = flags["qw"] if flags["qw"] is not None else 1.0
        return _normalized([*translation, get["qx"], get["qy"], get["qz"], qw]), frame, child
    qx, qy, qz, qw = quaternion_from_euler(get["roll"], get["pitch"], get["yaw"])
    return (get["x"], get["y"], get["z"], qx, qy, qz, qw), frame, child


def _normalized(values: list[float]) -> Pose7:
    x, y, z, qx, qy, qz, qw = values
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if not norm > 0 or not math.isfinite(norm):
        raise CliError(f"the quaternion {values[3:]} cannot be normalized")
    return (x, y, z, qx / norm, qy / norm, qz / norm, qw / norm)


@tf_app.command(
    "static", context_settings={"ignore_unknown_options": True, "allow_extra_args": True}
)
def static(
    args: list[str] = typer.Argument(
        None, help="x y z yaw pitch roll frame_id child_frame_id, or x y z qx qy qz qw frame child"
    ),
    x: float = typer.Option(None, "--x"),
    y: float = typer.Option(None, "--y"),
    z: float = typer.Option(None, "--z"),
    roll: float = typer.Option(None, "--roll"),
    pitch: float = typer.Option(None, "--pitch"),
    yaw: float = typer.Option(None, "--yaw"),
    qx: float = typer.Option(None, "--qx"),
    qy: float = typer.Option(None, "--qy"),
    qz: float = typer.Option(None, "--qz"),
    qw: float = typer.Option(None, "--qw"),
    frame_id: str = typer.Option(None, "--frame-id"),
    child_frame_id: str = typer.Option(None, "--child-frame-id"),
) -> None:
    """Publish a static transform on /tf_static until stopped (as static_transform_publisher).

    The positional forms keep static_transform_publisher's order, yaw before pitch before
    roll: `x y z yaw pitch roll frame child` or `x y z qx qy qz qw frame child`. The flags
    name each value.

    Example: aiorobo tf static --x 0.1 --z 0.2 --yaw 1.57 --frame-id base_link
    --child-frame-id laser
    """
    flags = {
        "x": x, "y": y, "z": z, "roll": roll, "pitch": pitch, "yaw": yaw,
        "qx": qx, "qy": qy, "qz": qz, "qw": qw,
        "frame_id": frame_id, "child_frame_id": child_frame_id,
    }  # fmt: skip
    try:
        pose, frame, child = static_transform(list(args or []), flags)
    except CliError as error:
        fail(str(error))

    async def main() -> None:
        from aiorobo import Node
        from aiorobo.tf import StaticTransformBroadcaster, transform_stamped

        async with introspection_node() as cli:
            name = f"static_transform_publisher_{os.urandom(4).hex()}"
            async with Node(name, context=cli.context) as node:
                now = node.clock.now_ns()
                message = transform_stamped(pose, now, frame, child)
                await StaticTransformBroadcaster(node).send_transform(message)
                say(
                    "Spinning until stopped - publishing transform\n"
                    f"translation: {tuple(f'{v:f}' for v in pose[:3])}\n"
                    f"rotation: {tuple(f'{v:f}' for v in pose[3:])}\n"
                    f"from '{frame}' to '{child}'"
                )
                await until_interrupted(_forever)

    run_command(main)


async def _forever() -> None:
    import anyio

    await anyio.sleep_forever()
