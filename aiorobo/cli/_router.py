"""`aiorobo router`: a Zenoh router for multi-process nodes (like rmw_zenoh's rmw_zenohd)."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add the ``router`` command to the `aiorobo` application."""

    @app.command()
    def router(
        listen: list[str] = typer.Option(
            None,
            "--listen",
            "-l",
            help="Endpoint to listen on (repeatable). Default: tcp/127.0.0.1:7447.",
        ),
        connect: list[str] = typer.Option(
            None,
            "--connect",
            help="Another router to mesh with (repeatable), e.g. tcp/192.168.1.10:7447; "
            "retried for ever, so a router that restarts is joined again.",
        ),
        config: str = typer.Option(None, "--config", "-c", help="A Zenoh router config file."),
    ) -> None:
        """Run a Zenoh router until Ctrl-C; nodes with AIOROBO_TRANSPORT=zenoh connect to it.

        Example: aiorobo router --listen tcp/127.0.0.1:7447 --connect tcp/127.0.0.1:7448
        """
        from aiorobo.transport.zenoh.router import run_router

        raise typer.Exit(run_router(listen or None, connect=connect or None, config_file=config))
