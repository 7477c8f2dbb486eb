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
        config: str = typer.Option(None, "--config", "-c", help="A Zenoh router config file."),
    ) -> None:
        """Run a Zenoh router until Ctrl-C; nodes with AIOROBO_TRANSPORT=zenoh connect to it.

        Example: aiorobo router --listen tcp/127.0.0.1:7447
        """
        from aiorobo.transport.zenoh.router import run_router

        raise typer.Exit(run_router(listen or None, config_file=config))
