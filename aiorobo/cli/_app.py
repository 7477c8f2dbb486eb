"""The typer application: global transport options, ``demo``, and the command groups (each
in a module of its own, added by :func:`_register_command_groups`)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as distribution_version

import anyio
import typer

from aiorobo.cli._common import choice
from aiorobo.cli._help import show_flags_bare
from aiorobo.cli._shared import load_user_interfaces

show_flags_bare()

app = typer.Typer(
    help="aiorobo: asyncio-native ROS 2-compatible robotics.",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


@app.callback()
def _global_options(
    transport: str = typer.Option(
        None,
        "--transport",
        envvar="AIOROBO_TRANSPORT",
        help="memory, memory+cdr, zenoh or dds. Introspection commands default to zenoh (to see "
        "other processes); run, launch and demo to the environment's choice (memory).",
    ),
    connect: list[str] = typer.Option(
        [],
        "--connect",
        envvar="AIOROBO_CONNECT",
        help="Zenoh endpoint(s) to connect to, e.g. tcp/127.0.0.1:7447 (default: the local "
        "router). Repeat for several.",
    ),
    version: bool = typer.Option(
        False,
        "--version",
        is_eager=True,
        callback=lambda shown: _print_version() if shown else None,
        help="Print aiorobo's version and exit.",
    ),
    interfaces: list[str] = typer.Option(
        [],
        "--interfaces",
        help="A folder of your own interface packages (.msg/.srv/.action), for the commands "
        "that decode messages. Repeat for several; also AIOROBO_INTERFACE_PATH (separated "
        "like PATH).",
    ),
) -> None:
    """aiorobo: asyncio-native ROS 2-compatible robotics.

    Example: aiorobo --connect tcp/127.0.0.1:7447 topic list -t
    """
    choice.transport = transport or None
    choice.connect = [e for item in connect for e in item.split(",") if e]
    load_user_interfaces(interfaces)


def package_version() -> str:
    """The installed aiorobo distribution's version."""
    try:
        return distribution_version("aiorobo")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "unknown (not installed)"


def _print_version() -> None:
    print(f"aiorobo {package_version()}")
    raise typer.Exit(0)


@app.command()
def demo(
    count: int = typer.Option(5, help="How many messages the listener waits for."),
    rate: float = typer.Option(10.0, help="The talker's rate in Hz."),
) -> None:
    """Run a talker, a listener, a service and an action in one process, then stop.

    Example: aiorobo demo --count 3
    """
    from aiorobo.tools.demo import run_demo

    anyio.run(lambda: run_demo(count=count, rate_hz=rate))


def _register_command_groups() -> None:
    """Each command group lives in a module of its own and adds itself here."""
    from aiorobo.cli import (
        _bag,
        _foxglove,
        _introspection,
        _launch,
        _lifecycle,
        _reliability,
        _router,
        _tf,
    )

    modules = (_introspection, _launch, _router, _bag, _foxglove, _reliability, _lifecycle, _tf)
    for module in modules:
        module.register(app)


_register_command_groups()
