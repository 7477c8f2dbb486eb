"""`aiorobo node list | info` and `aiorobo param list | get | set | dump | load | describe`."""

from __future__ import annotations

from typing import Any

import typer

from aiorobo.cli._common import CliError, CliTimeout, introspection_node, run_command
from aiorobo.cli._shared import settle

node_app = typer.Typer(help="Nodes: list, info.")
param_app = typer.Typer(help="Parameters of other nodes: list, get, set, dump, load, describe.")

_TIMEOUT = 5.0


def _fqn(name: str) -> str:
    return name if name.startswith("/") else f"/{name}"


async def _known_node(node: Any, name: str) -> str:
    """The node's fully qualified name once the graph has it (a loaded machine can take longer
    than the settle to discover it); a CliError naming the known ones after ``_TIMEOUT`` s."""
    from aiorobo.tools.introspection import node_names

    fqn = _fqn(name)
    if fqn not in node_names(node, include_hidden=True):
        await node.graph.wait_for_node(fqn, timeout=_TIMEOUT)
    if fqn not in node_names(node, include_hidden=True):
        shown = ", ".join(node_names(node)) or "none"
        raise CliError(f"unknown node {fqn} (known nodes: {shown})")
    return fqn


@node_app.command("list")
def node_list(
    include_hidden: bool = typer.Option(False, "-a", "--all", help="Include hidden nodes."),
    count: bool = typer.Option(False, "-c", "--count-nodes", help="Print only how many."),
) -> None:
    """List the nodes of the graph.

    Example: aiorobo node list
    """
    from aiorobo.tools.introspection import node_names

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            names = node_names(node, include_hidden=include_hidden)
            print(len(names) if count else "\n".join(names)) if names or count else None

    run_command(main)


@node_app.command("info")
def node_info(
    name: str = typer.Argument(..., help="The node's name, e.g. /robot1/talker."),
) -> None:
    """Show a node's publishers, subscribers, services and actions.

    Example: aiorobo node info /talker
    """
    from aiorobo.tools.introspection import node_endpoints

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            fqn = await _known_node(node, name)
            info = node_endpoints(node, fqn)
            print(fqn)
            for title, group in (
                ("Subscribers", info.subscribers),
                ("Publishers", info.publishers),
                ("Service Servers", info.service_servers),
                ("Service Clients", info.service_clients),
                ("Action Servers", info.action_servers),
                ("Action Clients", info.action_clients),
            ):
                print(f"  {title}:")
                for endpoint, types in group.items():
                    print(f"    {endpoint}: {', '.join(types)}")

    run_command(main)


async def _remote(node: Any, name: str) -> Any:
    from aiorobo import RemoteParameters

    return RemoteParameters(node, await _known_node(node, name))


def _param_command(fn: Any) -> Any:
    """Run ``fn(node)`` with the CLI node after discovery, mapping service waits to timeouts."""
    from aiorobo import ServiceTimeout, ServiceUnavailable

    async def main() -> Any:
        async with introspection_node() as node:
            await settle(node)
            try:
                return await fn(node)
            except ServiceUnavailable as error:
                raise CliError(f"no answer to parameter requests: {error}") from None
            except ServiceTimeout as error:
                raise CliTimeout(str(error)) from None

    return run_command(main)


@param_app.command("list")
def param_list(
    name: str = typer.Argument(None, help="A node (default: every node)."),
) -> None:
    """List the parameters of a node (or of every node).

    Example: aiorobo param list /talker
    """
    from aiorobo import ServiceUnavailable
    from aiorobo.tools.introspection import node_names

    async def body(node: Any) -> None:
        targets = [_fqn(name)] if name else node_names(node)
        for fqn in targets:
            remote = await _remote(node, fqn)
            try:
                listing = await remote.list(timeout=_TIMEOUT if name else 1.0)
            except ServiceUnavailable:
                if name:
                    raise
                continue
            print(f"{fqn}:")
            for parameter in sorted(listing.names):
                print(f"  {parameter}")

    _param_command(body)


@param_app.command("get")
def param_get(
    name: str = typer.Argument(..., help="The node."),
    parameter: str = typer.Argument(..., help="The parameter name."),
) -> None:
    """Print a parameter's value.

    Example: aiorobo param get /talker rate
    """
    from aiorobo.tools.param_tools import value_line

    async def body(node: Any) -> None:
        remote = await _remote(node, name)
        values = await remote.get_many([parameter], timeout=_TIMEOUT)
        if values[parameter] is None:
            raise CliError(f"parameter {parameter!r} is not declared on {remote.target}")
        print(value_line(values[parameter]))

    _param_command(body)


@param_app.command("set")
def param_set(
    name: str = typer.Argument(..., help="The node."),
    parameter: str = typer.Argument(..., help="The parameter name."),
    value: str = typer.Argument(..., help="The value, as YAML (1, 2.5, true, '[1, 2]', text)."),
) -> None:
    """Set a parameter (the value is read as YAML, as -p does).

    Example: aiorobo param set /talker rate 5.0
    """
    from aiorobo import ParameterError
    from aiorobo.args import parse_param_value

    async def body(node: Any) -> None:
        parsed = parse_param_value(value, name=parameter)
        remote = await _remote(node, name)
        try:
            await remote.set(parameter, parsed, timeout=_TIMEOUT)
        except ParameterError as error:
            raise CliError(f"Setting parameter failed: {error}") from None
        print("Set parameter successful")

    _param_command(body)


@param_app.command("dump")
def param_dump(name: str = typer.Argument(..., help="The node.")) -> None:
    """Print a node's parameters as a parameter file (YAML).

    Example: aiorobo param dump /talker > talker.yaml
    """
    from aiorobo.tools.param_tools import dump
    from aiorobo.tools.yaml_messages import to_yaml

    async def body(node: Any) -> None:
        remote = await _remote(node, name)
        print(to_yaml(await dump(remote, timeout=_TIMEOUT)), end="")

    _param_command(body)


@param_app.command("load")
def param_load(
    name: str = typer.Argument(..., help="The node."),
    path: str = typer.Argument(..., help="A parameter file."),
) -> None:
    """Set a node's parameters from a parameter file.

    Example: aiorobo param load /talker talker.yaml
    """
    from aiorobo.tools.param_tools import load

    async def body(node: Any) -> int:
        remote = await _remote(node, name)
        failed = 0
        for parameter, result in await load(remote, path, timeout=_TIMEOUT):
            if result.successful:
                print(f"Set parameter {parameter} successful")
            else:
                failed += 1
                print(f"Set parameter {parameter} failed: {result.reason}")
        return 1 if failed else 0

    raise typer.Exit(_param_command(body))


@param_app.command("describe")
def param_describe(
    name: str = typer.Argument(..., help="The node."),
    parameters: list[str] = typer.Argument(..., help="Parameter names."),
) -> None:
    """Describe parameters: type, description, constraints.

    Example: aiorobo param describe /talker rate
    """
    from aiorobo.tools.param_tools import describe_lines

    async def body(node: Any) -> None:
        remote = await _remote(node, name)
        for descriptor in await remote.describe(parameters, timeout=_TIMEOUT):
            print("\n".join(describe_lines(descriptor)))

    _param_command(body)
