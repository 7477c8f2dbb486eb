"""`aiorobo run` (one target's nodes) and `aiorobo launch` (a YAML file of nodes)."""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

import typer

from aiorobo.cli._common import CliError, choice, fail, run_command

_EXTRA = {"allow_extra_args": True, "ignore_unknown_options": True}
_TRANSPORT_HELP = "memory, memory+cdr or zenoh (also accepted before the subcommand)."
_CONNECT_HELP = "Zenoh endpoint(s) to connect to (also accepted before the subcommand)."


def _setup_logging(level: str | None) -> None:
    names = {"DEBUG": logging.DEBUG, "WARN": logging.WARNING, "ERROR": logging.ERROR}
    logging.basicConfig(
        level=names.get((level or "").upper(), logging.INFO),
        format="[%(levelname)s] [%(name)s]: %(message)s",
        stream=sys.stderr,
    )


def run(
    ctx: typer.Context,
    target: str = typer.Argument(..., help="module:node_or_factory, or file.py:attribute."),
    remap: list[str] = typer.Option([], "-r", "--remap", help="A remap rule from:=to."),
    param: list[str] = typer.Option([], "-p", "--param", help="A parameter name:=value."),
    params_file: list[str] = typer.Option([], "--params-file", help="A ROS 2 parameter file."),
    namespace: str = typer.Option(None, "--ns", "--namespace", help="Push the node(s) here."),
    name: str = typer.Option(None, "--name", help="Rename the node."),
    duration: float = typer.Option(None, help="Stop after this many seconds."),
    transport: str = typer.Option(None, "--transport", help=_TRANSPORT_HELP),
    connect: list[str] = typer.Option([], "--connect", help=_CONNECT_HELP),
) -> None:
    """Run the node(s) of a Python target until Ctrl-C. ROS-style arguments work too.

    Example: aiorobo run my_robot.talker:node -r chatter:=talk -p rate:=2.0 --ns /robot1

    Example: aiorobo run my_robot.talker:node --ros-args -r chatter:=talk --log-level debug
    """
    from aiorobo import Context, run_async
    from aiorobo.args import parse_ros_args
    from aiorobo.tools.node_loader import load_nodes, ros_argv

    extra = list(ctx.args)
    argv = ros_argv(
        name=name,
        namespace=namespace,
        remaps=remap,
        parameters=param,
        params_files=params_file,
        extra=extra,
    )
    try:
        level = parse_ros_args(argv).log_level
    except Exception as error:  # reported as one line below
        fail(" ".join(str(error).split()))
    _setup_logging(level)
    choice.override(transport, connect)
    chosen = choice.for_running()

    async def main() -> None:
        nodes = load_nodes(target, argv, base=Path.cwd())
        context = Context(transport=chosen, **choice.options(chosen))
        await run_async(*nodes, context=context, duration=duration)

    run_command(main)


def launch(
    path: str = typer.Argument(..., help="A launch file (YAML: a 'nodes:' list)."),
    duration: float = typer.Option(None, help="Stop every node after this many seconds."),
    transport: str = typer.Option(None, "--transport", help=_TRANSPORT_HELP),
    connect: list[str] = typer.Option([], "--connect", help=_CONNECT_HELP),
) -> None:
    """Start several nodes, in this process or as processes; Ctrl-C stops them all.

    Example: aiorobo launch examples/talker_listener.launch.yaml

    A launch file:

      nodes:
        - node: my_robot.talker:node
          name: talker
          namespace: /robot1
          remap: {chatter: talk}
          parameters: {rate: 2.0}
          respawn: true
        - node: my_robot.listener:node
          process: true        # a separate process (use the zenoh transport)
    """
    from aiorobo import Context
    from aiorobo.tools.launch import parse_launch, run_launch

    _setup_logging(None)
    choice.override(transport, connect)
    chosen = choice.for_running()

    async def main() -> int:
        description = parse_launch(path)
        if any(e.process for e in description.nodes) and (chosen or "memory") != "zenoh":
            raise CliError(
                "process: true nodes can only talk to each other over a network transport: "
                "add --transport zenoh (and run `aiorobo router`)"
            )
        context = Context(transport=chosen, **choice.options(chosen))
        env = dict(os.environ)
        env.update(choice.child_env())
        paths = [str(Path.cwd()), str(description.base), env.get("PYTHONPATH", "")]
        env["PYTHONPATH"] = os.pathsep.join(p for p in paths if p)
        env.setdefault("PYTHONUNBUFFERED", "1")
        report = await run_launch(
            description,
            context=context,
            duration=duration,
            env=env,
            echo=lambda line: print(line, flush=True),
        )
        return 1 if report.crashes else 0

    raise typer.Exit(run_command(main))


def register(app: typer.Typer) -> None:
    """Add this module's commands to the `aiorobo` application."""
    app.command("run", context_settings=_EXTRA)(run)
    app.command("launch")(launch)
