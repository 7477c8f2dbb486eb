"""What the command groups share: the chosen transport, the CLI's own hidden node, running an
async command with clean errors (one line, exit code 2, no traceback), and interruption."""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from typing import Any, NoReturn, TypeVar

import anyio
import typer

from aiorobo import AioroboError, CliError, CliTimeout, TransportError

__all__ = [
    "EXIT_ERROR",
    "EXIT_TIMEOUT",
    "CliError",
    "CliTimeout",
    "TransportChoice",
    "choice",
    "fail",
    "introspection_node",
    "run_command",
    "say",
    "until_interrupted",
]

T = TypeVar("T")

#: exit code of a clear error: unknown topic/type/node, bad input, unreachable router
EXIT_ERROR = 2
#: exit code when a wait (--timeout) ran out
EXIT_TIMEOUT = 1
#: ``--transport``/``--connect`` set by the app callback; read by every command
_INTROSPECTION_DEFAULT = "zenoh"
#: how long an introspection command tries to reach the Zenoh router
ROUTER_TIMEOUT_MS = 2000


@dataclass(slots=True)
class TransportChoice:
    """The transport chosen on the command line (``None``: decide per command)."""

    transport: str | None = None
    connect: list[str] = field(default_factory=list)

    def override(self, transport: str | None, connect: list[str]) -> None:
        """Apply ``--transport``/``--connect`` given after a subcommand (they win over the
        ones given before it)."""
        if transport:
            self.transport = transport
        if connect:
            self.connect = [e for item in connect for e in item.split(",") if e]

    def for_introspection(self) -> str:
        """Introspection sees other processes: Zenoh unless told otherwise."""
        return self.transport or os.environ.get("AIOROBO_TRANSPORT") or _INTROSPECTION_DEFAULT

    def for_running(self) -> str | None:
        """run/launch/demo use the environment's choice (memory by default)."""
        return self.transport or os.environ.get("AIOROBO_TRANSPORT") or None

    def options(self, transport: str | None) -> dict[str, Any]:
        """Context keyword arguments for ``transport``."""
        if transport == "zenoh" and self.connect:
            return {"connect": list(self.connect)}
        return {}

    def child_env(self) -> dict[str, str]:
        """Environment for child processes so that they join the same graph."""
        env: dict[str, str] = {}
        transport = self.for_running()
        if transport:
            env["AIOROBO_TRANSPORT"] = transport
        if self.connect:
            env["AIOROBO_CONNECT"] = ",".join(self.connect)
        return env


choice = TransportChoice()


def say(text: str) -> None:
    """A status line on stderr (stdout stays for data)."""
    print(text, file=sys.stderr, flush=True)


def fail(message: str, code: int = EXIT_ERROR) -> NoReturn:
    """Print ``error: message`` on stderr and exit with ``code``."""
    print(f"error: {message}", file=sys.stderr, flush=True)
    raise typer.Exit(code)


def run_command(fn: Callable[[], Awaitable[T]]) -> T:
    """Run an async command; library errors become one line and exit code 2."""
    try:
        return anyio.run(fn)
    except CliTimeout as error:
        fail(str(error), EXIT_TIMEOUT)
    except AioroboError as error:
        fail(_one_line(error))
    except BaseExceptionGroup as group:
        inner = _single(group)
        if isinstance(inner, CliTimeout):
            fail(str(inner), EXIT_TIMEOUT)
        if isinstance(inner, AioroboError):
            fail(_one_line(inner))
        raise
    except KeyboardInterrupt:
        raise typer.Exit(130) from None


def _single(error: BaseException) -> BaseException:
    while isinstance(error, BaseExceptionGroup) and len(error.exceptions) == 1:
        error = error.exceptions[0]
    return error


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


@asynccontextmanager
async def introspection_node(*, transport: str | None = None) -> AsyncIterator[Any]:
    """The CLI's own hidden node (``/_aiorobo_cli_<pid>``), on the introspection transport."""
    from aiorobo import Context, Node

    name = transport or choice.for_introspection()
    options = choice.options(name)
    if name == "zenoh":  # fail fast (one line) when no router answers
        options["config"] = {
            "connect/timeout_ms": {"router": -1, "peer": ROUTER_TIMEOUT_MS, "client": 0},
            "connect/exit_on_failure": {"router": False, "peer": True, "client": True},
        }
    context = Context(transport=name, **options)
    try:
        await context.start()
    except TransportError as error:
        tried = getattr(context.transport, "connect_endpoints", None) or choice.connect
        where = ", ".join(tried) or "tcp/127.0.0.1:7447"
        raise CliError(
            f"cannot reach a Zenoh router at {where}: start one with `aiorobo router` "
            f"or pass --connect ({_one_line(error).split(' at /')[0]})"
        ) from None
    async with context:
        node = Node(f"_aiorobo_cli_{os.getpid()}", context=context, parameter_services=False)
        async with node:
            yield node


async def until_interrupted(
    fn: Callable[[], Awaitable[Any]], *, duration: float | None = None
) -> bool:
    """Run ``fn`` until it returns, ``duration`` passes or SIGINT/SIGTERM arrives; True when it
    was interrupted (by a signal or the duration)."""
    interrupted = False
    async with anyio.create_task_group() as group:

        async def watch() -> None:
            nonlocal interrupted
            with anyio.move_on_after(duration):
                with anyio.open_signal_receiver(signal.SIGINT, signal.SIGTERM) as signals:
                    async for _ in signals:
                        break
            interrupted = True
            group.cancel_scope.cancel()

        async def work() -> None:
            await fn()
            group.cancel_scope.cancel()

        group.start_soon(watch)
        group.start_soon(work)
    return interrupted
