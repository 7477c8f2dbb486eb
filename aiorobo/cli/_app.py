"""The typer application and its commands."""

from __future__ import annotations

import anyio
import typer

app = typer.Typer(
    help="aiorobo: asyncio-native ROS 2-compatible robotics.",
    no_args_is_help=True,
    add_completion=True,
)
interface_app = typer.Typer(help="Interfaces (.msg/.srv/.action): list, show, generate.")
app.add_typer(interface_app, name="interface")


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


@interface_app.command("generate")
def interface_generate(
    source: str = typer.Argument(None, help="An interface package folder, or a folder of them."),
    out: str = typer.Option(None, "--out", "-o", help="Where to write the Python package."),
    check: bool = typer.Option(False, help="Only check that the generated code is current."),
) -> None:
    """Generate Python message classes from .msg/.srv/.action files.

    Example: aiorobo interface generate examples/my_robot_interfaces --out build/
    """
    from aiorobo.codegen import main as codegen_main

    argv: list[str] = []
    if source:
        argv.append(source)
    if out:
        argv += ["--out", out]
    if check:
        argv.append("--check")
    raise typer.Exit(codegen_main(argv))


def _register_command_groups() -> None:
    """Each command group lives in a module of its own and adds itself here."""
    from aiorobo.cli import _bag, _foxglove, _introspection, _launch, _router

    for module in (_introspection, _launch, _router, _bag, _foxglove):
        module.register(app)


_register_command_groups()
