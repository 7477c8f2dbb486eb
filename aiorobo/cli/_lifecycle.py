"""`aiorobo lifecycle nodes | get | list | set`: ``ros2 lifecycle``'s verbs and output.

Managed nodes are the nodes serving ``<node>/get_state`` of type
``lifecycle_msgs/srv/GetState``, as ``ros2 lifecycle`` finds them; every verb speaks only the
ROS 2 lifecycle services, so it works against rclcpp/rclpy managed nodes too.
"""

from __future__ import annotations

import sys
from typing import Any

import typer

from aiorobo.cli._common import introspection_node, run_command
from aiorobo.cli._shared import settle

lifecycle_app = typer.Typer(help="Managed (lifecycle) nodes: nodes, get, list, set.")

#: how long a verb waits for a node's lifecycle service
SERVICE_TIMEOUT = 10.0
_GET_STATE_TYPE = "lifecycle_msgs/srv/GetState"


def _absolute(name: str) -> str:
    return name if name.startswith("/") else f"/{name}"


def _managed_nodes(node: Any, include_hidden: bool) -> list[str]:
    from aiorobo.tools.introspection import node_names

    services = node.graph.service_names_and_types()
    return [
        fqn
        for fqn in node_names(node, include_hidden=include_hidden)
        if _GET_STATE_TYPE in services.get(f"{fqn.rstrip('/')}/get_state", [])
    ]


async def _call(node: Any, srv_type: Any, name: str, request: Any) -> Any:
    client = node.create_client(srv_type, name)
    if not await client.wait_for_service(timeout=SERVICE_TIMEOUT):
        raise TimeoutError(f"service {name} is not available")
    return await client.call(request, timeout=SERVICE_TIMEOUT)


def _refuse(message: str) -> int:
    """What ``ros2 lifecycle`` does with a returned message: stderr, exit code 1."""
    print(message, file=sys.stderr, flush=True)
    return 1


@lifecycle_app.command("nodes")
def lifecycle_nodes(
    include_hidden: bool = typer.Option(False, "-a", "--all", help="Include hidden nodes."),
    count: bool = typer.Option(False, "-c", "--count-nodes", help="Print only how many."),
) -> None:
    """List the managed nodes of the graph.

    Example: aiorobo lifecycle nodes
    """

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            names = _managed_nodes(node, include_hidden)
        if count:
            print(len(names))
        elif names:
            print(*names, sep="\n")

    run_command(main)


@lifecycle_app.command("get")
def lifecycle_get(
    node_name: str = typer.Argument(None, help="The node (all managed nodes if omitted)."),
    include_hidden: bool = typer.Option(
        False, "--include-hidden-nodes", help="Consider hidden nodes as well."
    ),
) -> None:
    """Print a managed node's state as ``label [id]`` (every node's, prefixed, if no name).

    Example: aiorobo lifecycle get /camera
    """
    from aiorobo._msgs.lifecycle_msgs.srv import GetState

    async def main() -> int:
        async with introspection_node() as node:
            await settle(node)
            names = _managed_nodes(node, include_hidden)
            if node_name:
                wanted = _absolute(node_name)
                if wanted not in names:
                    return _refuse("Node not found")
                names = [wanted]
            code = 0
            for name in sorted(names):
                try:
                    reply = await _call(node, GetState, f"{name}/get_state", GetState.Request())
                except Exception as error:
                    print(
                        f"Exception while calling service of node '{name}': {error}",
                        file=sys.stderr,
                    )
                    code = 1
                    continue
                state = reply.current_state
                prefix = "" if node_name else f"{name}: "
                print(f"{prefix}{state.label} [{state.id}]", flush=True)
            return code if node_name else 0

    raise typer.Exit(run_command(main))


@lifecycle_app.command("list")
def lifecycle_list(
    node_name: str = typer.Argument(..., help="The managed node."),
    all_transitions: bool = typer.Option(
        False, "-a", "--all", help="Display all existing transitions."
    ),
) -> None:
    """List the transitions available now (``--all``: the whole transition graph).

    Example: aiorobo lifecycle list /camera
    """
    from aiorobo._msgs.lifecycle_msgs.srv import GetAvailableTransitions

    async def main() -> int:
        async with introspection_node() as node:
            await settle(node)
            name = _absolute(node_name)
            if name not in _managed_nodes(node, True):
                return _refuse("Node not found")
            service = "get_transition_graph" if all_transitions else "get_available_transitions"
            try:
                reply = await _call(
                    node,
                    GetAvailableTransitions,
                    f"{name}/{service}",
                    GetAvailableTransitions.Request(),
                )
            except Exception as error:
                return _refuse(f"Exception while calling service of node '{node_name}': {error}")
            for t in reply.available_transitions:
                print(
                    f"- {t.transition.label} [{t.transition.id}]\n"
                    f"\tStart: {t.start_state.label}\n"
                    f"\tGoal: {t.goal_state.label}"
                )
            return 0

    raise typer.Exit(run_command(main))


@lifecycle_app.command("set")
def lifecycle_set(
    node_name: str = typer.Argument(..., help="The managed node."),
    transition: str = typer.Argument(..., help="A transition label (configure...) or id."),
    include_hidden: bool = typer.Option(
        False, "--include-hidden-nodes", help="Consider hidden nodes as well."
    ),
) -> None:
    """Trigger a transition; prints ``Transitioning successful`` (or ``failed``, exit 1).

    Example: aiorobo lifecycle set /camera configure
    """
    from aiorobo._msgs.lifecycle_msgs.srv import ChangeState, GetAvailableTransitions

    async def main() -> int:
        async with introspection_node() as node:
            await settle(node)
            name = _absolute(node_name)
            if name not in _managed_nodes(node, include_hidden):
                return _refuse("Node not found")
            try:
                reply = await _call(
                    node,
                    GetAvailableTransitions,
                    f"{name}/get_available_transitions",
                    GetAvailableTransitions.Request(),
                )
            except Exception as error:
                return _refuse(f"Exception while calling service of node '{node_name}': {error}")
            available = [t.transition for t in reply.available_transitions]
            chosen = next((t for t in available if t.label == transition), None)
            if chosen is None:
                chosen = next((t for t in available if str(t.id) == transition), None)
            if chosen is None:
                listing = "".join(f"\n- {t.label} [{t.id}]" for t in available)
                return _refuse(f"Unknown transition requested, available ones are:{listing}")
            try:
                result = await _call(
                    node,
                    ChangeState,
                    f"{name}/change_state",
                    ChangeState.Request(transition=chosen),
                )
            except Exception as error:
                print(
                    f"Exception while calling service of node '{node_name}': {error}",
                    file=sys.stderr,
                )
                return 1
            if result.success:
                print("Transitioning successful")
                return 0
            print("Transitioning failed", file=sys.stderr)
            return 1

    raise typer.Exit(run_command(main))


def register(app: typer.Typer) -> None:
    """Add ``aiorobo lifecycle`` to the application."""
    app.add_typer(lifecycle_app, name="lifecycle")
