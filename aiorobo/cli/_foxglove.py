"""`aiorobo foxglove`: every topic of the graph, live, on the Foxglove WebSocket protocol."""

from __future__ import annotations

import typer

from aiorobo.cli._common import fail, introspection_node, run_command, say


def register(app: typer.Typer) -> None:
    """Add the ``foxglove`` command to the `aiorobo` application."""

    @app.command()
    def foxglove(
        host: str = typer.Option("127.0.0.1", help="Address to listen on (loopback by default)."),
        port: int = typer.Option(8765, help="Port to listen on (0: a free one)."),
    ) -> None:
        """Bridge the graph to Foxglove or Lichtblick (ws://HOST:PORT) until Ctrl-C.

        Accepts both subprotocol names (foxglove.sdk.v1 and foxglove.websocket.v1); cdr
        messages with ros2msg schemas, passed through untouched; new topics appear live.

        Example: aiorobo foxglove --port 8765
        """
        import anyio

        from aiorobo.cli._common import until_interrupted
        from aiorobo.tools.foxglove import FoxgloveBridge

        if not 0 <= port <= 65535:
            fail(f"invalid --port {port}")

        async def main() -> None:
            async with introspection_node() as node, FoxgloveBridge(node, host, port) as bridge:
                say(f"Foxglove bridge on ws://{host}:{bridge.port} (Ctrl-C to stop)")
                await until_interrupted(anyio.sleep_forever)

        run_command(main)
