"""`aiorobo` introspection commands: topic, service, action, node, param, interface, graph.

Each group lives in a module of its own; this one adds them all to the application.
"""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add this module's commands to the `aiorobo` application."""
    from aiorobo.cli._graph import graph
    from aiorobo.cli._interfaces import interface_app
    from aiorobo.cli._nodes import node_app, param_app
    from aiorobo.cli._services import action_app, service_app
    from aiorobo.cli._topics import topic_app

    app.add_typer(topic_app, name="topic")
    app.add_typer(service_app, name="service")
    app.add_typer(action_app, name="action")
    app.add_typer(node_app, name="node")
    app.add_typer(param_app, name="param")
    app.add_typer(interface_app, name="interface")
    app.command("graph")(graph)
