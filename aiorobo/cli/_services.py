"""`aiorobo service list | type | find | call` and `aiorobo action list | info | send_goal`."""

from __future__ import annotations

from typing import Any

import anyio
import typer

from aiorobo.cli._common import CliError, CliTimeout, introspection_node, run_command, say
from aiorobo.cli._shared import interface, resolve, settle

service_app = typer.Typer(help="Services: list, type, find, call.")
action_app = typer.Typer(help="Actions: list, info, send_goal.")

_TIMEOUT_HELP = "Give up after this many seconds (exit code 1)."


def _kind_check(cls: Any, kind: str, type_name: str) -> None:
    from aiorobo import Action, Service

    expected = {"srv": Service, "action": Action}[kind]
    if not (isinstance(cls, type) and issubclass(cls, expected)):
        raise CliError(f"{type_name} is not a {'service' if kind == 'srv' else 'action'} type")


@service_app.command("list")
def service_list(
    show_types: bool = typer.Option(False, "-t", "--show-types", help="Show each type."),
    include_hidden: bool = typer.Option(False, "-a", "--all", help="Include hidden services."),
) -> None:
    """List the services of the graph.

    Example: aiorobo service list -t
    """
    from aiorobo.tools.introspection import service_names_and_types

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            found = service_names_and_types(node, include_hidden=include_hidden)
            for name, types in found.items():
                print(f"{name} [{', '.join(types)}]" if show_types else name)

    run_command(main)


@service_app.command("type")
def service_type(name: str = typer.Argument(..., help="The service name.")) -> None:
    """Print a service's type.

    Example: aiorobo service type /add_two_ints
    """

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            service = resolve(node, name)
            found = node.graph.service_names_and_types()
            if service not in found:
                raise CliError(f"unknown service {service}")
            for type_name in found[service]:
                print(type_name)

    run_command(main)


@service_app.command("find")
def service_find(type_name: str = typer.Argument(..., help="A service type.")) -> None:
    """List the services of a type.

    Example: aiorobo service find example_interfaces/srv/AddTwoInts
    """
    from aiorobo.tools.introspection import find_by_type, service_names_and_types

    async def main() -> None:
        interface(type_name)
        async with introspection_node() as node:
            await settle(node)
            for name in find_by_type(service_names_and_types(node), type_name):
                print(name)

    run_command(main)


async def _service_type(node: Any, service: str, type_name: str, timeout: float) -> Any:
    """The class of a service type: known here, or described by a node of the graph."""
    from aiorobo.cli._shared import interface_on_graph

    try:
        return interface(type_name)
    except CliError:
        pass
    await settle(node)
    return await interface_on_graph(node, type_name, timeout=timeout)


@service_app.command("call")
def service_call(
    name: str = typer.Argument(..., help="The service name."),
    type_name: str = typer.Argument(..., help="The service type."),
    values: str = typer.Argument("{}", help="The request as YAML, e.g. '{a: 1, b: 2}'."),
    timeout: float = typer.Option(10.0, help=_TIMEOUT_HELP),
) -> None:
    """Call a service with a request given as YAML and print the response.

    Example: aiorobo service call /add_two_ints example_interfaces/srv/AddTwoInts '{a: 2, b: 3}'
    """
    from aiorobo import ServiceTimeout, ServiceUnavailable
    from aiorobo.tools.yaml_messages import message_from_text, message_to_yaml

    async def main() -> None:
        async with introspection_node() as node:
            service = resolve(node, name)
            srv_type = await _service_type(node, service, type_name, timeout)
            _kind_check(srv_type, "srv", type_name)
            request = message_from_text(srv_type.Request, values)
            client = node.create_client(srv_type, service)
            if not client.service_is_ready():
                say(f"waiting for service {service}...")
                if not await client.wait_for_service(timeout=timeout):
                    raise CliTimeout(f"timed out after {timeout:g} s waiting for service {service}")
            print(f"requester: making request: {request!r}\n")
            try:
                response = await client.call(request, timeout=timeout)
            except (ServiceTimeout, ServiceUnavailable) as error:
                raise CliTimeout(str(error)) from None
            print("response:")
            print(message_to_yaml(response), end="", flush=True)

    run_command(main)


@action_app.command("list")
def action_list(
    show_types: bool = typer.Option(False, "-t", "--show-types", help="Show each type."),
) -> None:
    """List the actions of the graph.

    Example: aiorobo action list -t
    """
    from aiorobo.tools.introspection import action_names_and_types

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            for name, types in action_names_and_types(node).items():
                print(f"{name} [{', '.join(types)}]" if show_types else name)

    run_command(main)


@action_app.command("info")
def action_info(
    name: str = typer.Argument(..., help="The action name."),
    show_types: bool = typer.Option(False, "-t", "--show-types", help="Show the types."),
) -> None:
    """Show an action's servers and clients.

    Example: aiorobo action info /fibonacci -t
    """
    from aiorobo.tools.introspection import action_names_and_types, action_servers_and_clients

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            action = resolve(node, name)
            actions = action_names_and_types(node)
            if action not in actions:
                raise CliError(f"unknown action {action} (known: {', '.join(actions) or 'none'})")
            servers, clients = action_servers_and_clients(node, action)
            suffix = f" [{', '.join(actions[action])}]" if show_types else ""
            print(f"Action: {action}")
            print(f"Action clients: {len(clients)}")
            for endpoint in clients:
                print(f"    {endpoint.node_fqn}{suffix}")
            print(f"Action servers: {len(servers)}")
            for endpoint in servers:
                print(f"    {endpoint.node_fqn}{suffix}")

    run_command(main)


@action_app.command("send_goal")
def action_send_goal(
    name: str = typer.Argument(..., help="The action name."),
    type_name: str = typer.Argument(..., help="The action type."),
    values: str = typer.Argument("{}", help="The goal as YAML, e.g. '{order: 5}'."),
    feedback: bool = typer.Option(False, "-f", "--feedback", help="Print the feedback."),
    full: bool = typer.Option(
        False, "--full", help="Print arrays in full (else arrays over 16 values are shortened)."
    ),
    timeout: float = typer.Option(None, help="Give up waiting for the server after this long."),
) -> None:
    """Send a goal and print its result (and feedback); Ctrl-C cancels the goal.

    Example: aiorobo action send_goal /fibonacci
    action_tutorials_interfaces/action/Fibonacci '{order: 5}' --feedback
    """
    from aiorobo.tools.yaml_messages import message_from_text

    async def main() -> int:
        action_type = interface(type_name)
        _kind_check(action_type, "action", type_name)
        goal = message_from_text(action_type.Goal, values)
        async with introspection_node() as node:
            action = resolve(node, name)
            client = node.create_action_client(action_type, action)
            if not client.server_is_ready():
                say(f"waiting for action server {action}...")
                if not await client.wait_for_server(timeout=timeout):
                    raise CliTimeout(f"timed out after {timeout:g} s waiting for action {action}")
            return await _send_goal(client, goal, feedback, full)

    raise typer.Exit(run_command(main))


async def _send_goal(client: Any, goal: Any, show_feedback: bool, full: bool) -> int:
    """Send, follow and print one goal; a signal cancels it (exit code 1)."""
    from aiorobo import GoalAborted, GoalCanceled, GoalRejected
    from aiorobo.cli._common import until_interrupted
    from aiorobo.tools.yaml_messages import message_to_yaml

    def show(message: Any) -> str:
        return _indent(message_to_yaml(message, full=full))

    print("Sending goal:")
    print(show(goal), flush=True)
    outcome: dict[str, Any] = {}

    async def follow() -> None:
        async with client.send_goal(goal) as handle:
            outcome["id"] = handle.id_text
            print(f"Goal accepted with ID: {outcome['id']}\n", flush=True)
            async for message in handle:
                if show_feedback:
                    print("Feedback:")
                    print(show(message), flush=True)
            outcome["result"] = await handle.result()

    try:
        interrupted = await until_interrupted(follow)
    except GoalRejected:
        print("Goal was rejected.")
        return 1
    except (GoalAborted, GoalCanceled) as error:
        status = "ABORTED" if isinstance(error, GoalAborted) else "CANCELED"
        if error.result is not None:
            print("Result:")
            print(show(error.result))
        print(f"Goal finished with status: {status}")
        return 1
    if interrupted:
        with anyio.CancelScope(shield=True):
            print(f"Goal canceled (interrupted): {outcome.get('id', 'not accepted yet')}")
        return 1
    print("Result:")
    print(show(outcome["result"]))
    print("Goal finished with status: SUCCEEDED", flush=True)
    return 0


def _indent(text: str) -> str:
    return "\n".join(f"    {line}" for line in text.rstrip("\n").splitlines())
