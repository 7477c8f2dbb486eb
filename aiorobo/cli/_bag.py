"""`aiorobo bag record | play | info | reindex`: rosbag2-compatible MCAP bags."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from aiorobo.cli._common import CliError, fail, introspection_node, run_command, say

bag_app = typer.Typer(help="Bags (rosbag2-style MCAP): record, play, info, reindex.")


def _split_values(values: list[str] | None) -> list[str]:
    return [v for item in values or [] for v in item.split(",") if v]


def _remaps(values: list[str] | None) -> dict[str, str]:
    remap: dict[str, str] = {}
    for item in values or []:
        old, sep, new = item.partition(":=")
        if not sep or not old or not new:
            fail(f"invalid --remap {item!r}: expected OLD:=NEW")
        remap[old] = new
    return remap


@bag_app.command("record")
def bag_record(
    topics: list[str] = typer.Argument(None, help="Topics to record (or -a for all)."),
    all_topics: bool = typer.Option(
        False, "-a", "--all", help="Record every topic, also new ones."
    ),
    output: str = typer.Option(None, "-o", "--output", help="Bag directory (default: dated)."),
    exclude: str = typer.Option(None, "-x", "--exclude", help="Skip topics matching this regex."),
    include_hidden: bool = typer.Option(False, "--include-hidden-topics", help="Record hidden."),
    max_bag_size: int = typer.Option(0, "-b", "--max-bag-size", help="Split at this many bytes."),
    max_bag_duration: float = typer.Option(
        0.0, "-d", "--max-bag-duration", help="Split after this many seconds."
    ),
    compression: str = typer.Option("zstd", help="Chunk compression: zstd, lz4 or none."),
) -> None:
    """Record topics into a bag directory (NAME/metadata.yaml + NAME_0.mcap ...) until Ctrl-C.

    Example: aiorobo bag record -a -o my_bag --compression lz4
    """
    from aiorobo.bag import record
    from aiorobo.cli._common import until_interrupted

    if not all_topics and not topics:
        fail("give topics to record, or -a to record every topic")
    if all_topics and topics:
        fail("give either topics or -a, not both")

    async def main() -> None:
        async with introspection_node() as node:
            recorder = record(
                node,
                None if all_topics else topics,
                output,
                exclude=exclude,
                include_hidden=include_hidden,
                max_bag_size=max_bag_size,
                max_bag_duration=max_bag_duration,
                compression=compression,
            )
            async with recorder:
                say(f"Recording into {recorder.path} (Ctrl-C to stop) ...")

                async def forever() -> None:
                    import anyio

                    await anyio.sleep_forever()

                await until_interrupted(forever)
            say(str(recorder.summary))

    run_command(main)


def _progress_printer() -> Any:
    tty = sys.stderr.isatty()

    def show(status: Any) -> None:
        line = status.line()
        if tty:
            print(f"\r{line}\x1b[K", end="", file=sys.stderr, flush=True)
        else:
            print(line, file=sys.stderr, flush=True)

    return show


@bag_app.command("play")
def bag_play(
    path: str = typer.Argument(..., help="A bag directory or an .mcap file."),
    rate: float = typer.Option(1.0, "-r", "--rate", help="Playback rate (> 0)."),
    loop: bool = typer.Option(False, "-l", "--loop", help="Play again and again."),
    topics: list[str] = typer.Option(None, "--topics", help="Only these topics (repeat/commas)."),
    start_offset: float = typer.Option(0.0, "--start-offset", help="Skip this many seconds."),
    remap: list[str] = typer.Option(None, "-m", "--remap", help="Rename a topic: OLD:=NEW."),
    clock: float = typer.Option(0.0, "--clock", help="Publish /clock at this rate (Hz)."),
    paused: bool = typer.Option(False, "-p", "--paused", help="Start paused (Enter toggles)."),
    delay: float = typer.Option(0.0, "--delay", help="Wait this long before the first message."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show a progress line."),
) -> None:
    """Play a bag: recorded timing (scaled by --rate), recorded QoS; Enter pauses/resumes.

    Example: aiorobo bag play my_bag --rate 2 --clock 100 --remap /chatter:=/talk
    """
    import anyio

    from aiorobo.bag import Player
    from aiorobo.cli._common import until_interrupted

    remaps = _remaps(remap)
    wanted = _split_values(topics) or None

    async def main() -> None:
        async with introspection_node() as node:
            player = Player(
                node,
                path,
                rate=rate,
                loop=loop,
                topics=wanted,
                start_offset=start_offset,
                remap=remaps,
                clock_hz=clock,
                paused=paused,
                delay=delay,
                progress=_progress_printer() if progress else None,
            )
            for problem in player.info.problems:
                say(f"warning: {problem}")

            async def run() -> None:
                async with anyio.create_task_group() as tg:
                    if sys.stdin.isatty():
                        tg.start_soon(_keyboard, player)
                    await player.run()
                    tg.cancel_scope.cancel()

            await until_interrupted(run)
            if progress and sys.stderr.isatty():
                print(file=sys.stderr)
            counts = ", ".join(f"{t}: {n}" for t, n in sorted(player.summary.published.items()))
            say(f"Published {sum(player.summary.published.values())} messages ({counts})")

    run_command(main)


async def _keyboard(player: Any) -> None:
    """Enter toggles pause (read in a worker thread: stdin has no async API)."""
    import anyio.to_thread

    while True:
        line = await anyio.to_thread.run_sync(sys.stdin.readline, abandon_on_cancel=True)
        if not line:
            return
        player.toggle_pause()


@bag_app.command("info")
def bag_info(path: str = typer.Argument(..., help="A bag directory or an .mcap file.")) -> None:
    """Show a bag's files, size, duration, start/end and topics (like `ros2 bag info`).

    Example: aiorobo bag info my_bag
    """
    from aiorobo.bag import info

    async def main() -> None:
        print(str(info(path)).lstrip("\n"))

    run_command(main)


@bag_app.command("reindex")
def bag_reindex(
    path: str = typer.Argument(..., help="A bag directory or an .mcap file."),
    keep_damaged: bool = typer.Option(
        False, "--keep-damaged", help="Keep each rewritten file's original as NAME.damaged."
    ),
) -> None:
    """Recover a bag after a crash: rewrite unfinished or damaged files, rebuild metadata.yaml.

    Example: aiorobo bag reindex my_bag
    """
    from aiorobo.bag import reindex

    async def main() -> None:
        if not Path(path).exists():
            raise CliError(f"no bag at {path}")
        report = reindex(path, keep_original=keep_damaged)
        print(report)
        if report.info is not None:
            print(str(report.info).lstrip("\n"))

    run_command(main)


def register(app: typer.Typer) -> None:
    """Add the ``bag`` command group to the `aiorobo` application."""
    app.add_typer(bag_app, name="bag")
