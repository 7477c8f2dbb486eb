"""`aiorobo interface list | package | show | generate` (offline: no transport needed)."""

from __future__ import annotations

import typer

from aiorobo.cli._common import fail

interface_app = typer.Typer(help="Interfaces (.msg/.srv/.action): list, package, show, generate.")


def _guard(fn: object) -> None:
    from aiorobo import AioroboError

    try:
        fn()  # type: ignore[operator]
    except AioroboError as error:
        fail(" ".join(str(error).split()))


@interface_app.command("list")
def interface_list(
    only_msgs: bool = typer.Option(False, "-m", "--only-msgs", help="Messages only."),
    only_srvs: bool = typer.Option(False, "-s", "--only-srvs", help="Services only."),
    only_actions: bool = typer.Option(False, "-a", "--only-actions", help="Actions only."),
) -> None:
    """List the interfaces aiorobo ships, by kind.

    Example: aiorobo interface list -m
    """
    from aiorobo.tools.interface_text import interface_names

    chosen = [
        k for k, on in (("msg", only_msgs), ("srv", only_srvs), ("action", only_actions)) if on
    ]
    titles = {"msg": "Messages:", "srv": "Services:", "action": "Actions:"}
    for kind in chosen or ["msg", "srv", "action"]:
        print(titles[kind])
        for name in interface_names(kind):
            print(f"    {name}")


@interface_app.command("package")
def interface_package(package: str = typer.Argument(..., help="A package, e.g. std_msgs.")) -> None:
    """List the interfaces of one package.

    Example: aiorobo interface package std_srvs
    """
    from aiorobo.tools.interface_text import interface_names

    _guard(lambda: print("\n".join(interface_names(package=package))))


@interface_app.command("packages")
def interface_packages() -> None:
    """List the interface packages.

    Example: aiorobo interface packages
    """
    from aiorobo.tools.interface_text import package_names

    print("\n".join(package_names()))


@interface_app.command("show")
def interface_show(
    type_name: str = typer.Argument(..., help="A type, e.g. geometry_msgs/msg/PoseStamped."),
    no_expand: bool = typer.Option(False, "--no-expand", help="Do not expand nested types."),
) -> None:
    """Print a message, service or action definition (nested types expanded).

    Example: aiorobo interface show geometry_msgs/msg/PoseStamped
    """
    from aiorobo.tools.interface_text import show

    _guard(lambda: print(show(type_name, expand=not no_expand), end=""))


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
