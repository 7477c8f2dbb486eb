"""`aiorobo reliability soak | report`: load, faults and bad input, with figures."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add the ``reliability`` command group to the `aiorobo` application."""
    group = typer.Typer(help="Soaks, overload, fault injection and fuzzing, with figures.")
    app.add_typer(group, name="reliability")

    def _print(report: object) -> None:
        lines = report.lines()  # type: ignore[attr-defined]
        typer.echo("\n".join(lines))
        raise typer.Exit(1 if report.problems() else 0)  # type: ignore[attr-defined]

    @group.command()
    def soak(
        duration: float = typer.Option(60.0, min=0.5, help="Seconds of traffic per transport."),
        transport: str = typer.Option("both", help="memory, zenoh or both."),
    ) -> None:
        """Mixed traffic (10 nodes, 50 topics at 1-1000 Hz, services, actions); prints figures.

        Example: aiorobo reliability soak --duration 60
        """
        from aiorobo.tools.reliability import run_soaks

        choices = {"both": ["memory", "zenoh"], "memory": ["memory"], "zenoh": ["zenoh"]}
        if transport not in choices:
            typer.echo(f"error: unknown transport {transport!r} (memory, zenoh or both)")
            raise typer.Exit(2)
        _print(run_soaks(duration, choices[transport]))

    @group.command()
    def report(
        duration: float = typer.Option(4.0, min=0.5, help="Seconds of traffic per soak."),
    ) -> None:
        """Every check, short: soaks, overloads, kill -9 faults, fuzzing; prints the report.

        Example: aiorobo reliability report --duration 4
        """
        from aiorobo.tools.reliability import run_report

        _print(run_report(duration))
