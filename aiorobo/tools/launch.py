"""``aiorobo launch file.yaml``: several nodes with their names, namespaces, remaps and
parameters, in one process (one task each, sharing one context) or as separate processes
(``process: true``; they need a network transport such as Zenoh to talk to each other).

A launch file::

    nodes:
      - node: my_robot.talker:node        # module:attribute or file.py:attribute
        name: talker                      # optional: rename (__node)
        namespace: /robot1                # optional (__ns)
        remap: {chatter: talk}            # or a list of "from:=to"
        parameters: {rate: 2.0}           # -p values
        params_file: params.yaml          # relative to the launch file
        respawn: true                     # restart it when it crashes
        respawn_delay: 1.0
        process: false                    # true: a separate `aiorobo run` process
        args: ["--log-level", "debug"]    # more ROS arguments

A node that crashes is reported with its name (and restarted if ``respawn``); Ctrl-C (or the
``duration``) stops every node.

Managed (lifecycle) nodes are brought up by a lifecycle manager, as Nav2's
lifecycle_manager does, when the file has a ``lifecycle:`` section::

    lifecycle:
      nodes: [/camera, /detector]         # bring-up order (down in reverse)
      autostart: true                     # configure then activate them all at start
      timeout: 10.0                       # seconds per transition (and per node's services)

A failed bring-up is reported like a crash (with the node and the reason); on Ctrl-C the
manager brings the nodes down in reverse order before they stop.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Awaitable, Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import anyio
import anyio.abc
import yaml

from aiorobo import AioroboError, Context, LaunchError
from aiorobo.tools.node_loader import load_nodes, ros_argv

__all__ = [
    "LaunchError",
    "LaunchFile",
    "LaunchReport",
    "LifecycleSection",
    "NodeEntry",
    "parse_launch",
    "run_launch",
]

_KEYS = {
    "node",
    "name",
    "namespace",
    "remap",
    "parameters",
    "params_file",
    "respawn",
    "respawn_delay",
    "process",
    "args",
    "on_error",
}
#: how long stopping waits for a child process after SIGINT before killing it
STOP_GRACE = 5.0


@dataclass(frozen=True, slots=True)
class NodeEntry:
    """One node of a launch file."""

    target: str
    name: str | None = None
    namespace: str | None = None
    remaps: tuple[str, ...] = ()
    parameters: Mapping[str, object] = field(default_factory=dict)
    params_file: str | None = None
    respawn: bool = False
    respawn_delay: float = 1.0
    process: bool = False
    args: tuple[str, ...] = ()
    on_error: str = "raise"

    @property
    def label(self) -> str:
        """How reports name the entry before its node exists."""
        if self.name:
            return f"{(self.namespace or '').rstrip('/')}/{self.name}"
        return self.target

    def argv(self) -> list[str]:
        """The ``--ros-args`` list of this entry."""
        return ros_argv(
            name=self.name,
            namespace=self.namespace,
            remaps=self.remaps,
            parameters=self.parameters,
            params_files=[self.params_file] if self.params_file else [],
            extra=self.args,
        )


@dataclass(frozen=True, slots=True)
class LifecycleSection:
    """The ``lifecycle:`` section: which managed nodes to bring up, in order."""

    nodes: tuple[str, ...]
    autostart: bool = True
    timeout: float = 10.0


@dataclass(frozen=True, slots=True)
class LaunchFile:
    """A parsed launch file: its entries and the folder relative paths start from."""

    nodes: tuple[NodeEntry, ...]
    base: Path
    lifecycle: LifecycleSection | None = None


_LIFECYCLE_KEYS = {"nodes", "autostart", "timeout"}


def _lifecycle_section(raw: Any) -> LifecycleSection | None:
    if raw is None:
        return None
    where = "the 'lifecycle' section"
    if not isinstance(raw, Mapping):
        raise LaunchError(f"{where} must be a mapping with a 'nodes:' list")
    unknown = set(raw) - _LIFECYCLE_KEYS
    if unknown:
        raise LaunchError(
            f"{where}: unknown key(s) {', '.join(sorted(map(str, unknown)))} "
            f"(known: {', '.join(sorted(_LIFECYCLE_KEYS))})"
        )
    nodes = raw.get("nodes")
    if not isinstance(nodes, list) or not nodes or not all(isinstance(n, str) for n in nodes):
        raise LaunchError(f"{where}: 'nodes' must be a list of node names such as /camera")
    try:
        timeout = float(raw.get("timeout", 10.0))
    except (TypeError, ValueError):
        raise LaunchError(f"{where}: 'timeout' must be a number of seconds") from None
    if not timeout > 0:
        raise LaunchError(f"{where}: 'timeout' must be positive")
    autostart = raw.get("autostart", True)
    if not isinstance(autostart, bool):
        raise LaunchError(f"{where}: 'autostart' must be true or false")
    names = tuple(n if n.startswith("/") else f"/{n}" for n in nodes)
    return LifecycleSection(names, autostart, timeout)


def _entry(raw: Any, index: int, base: Path) -> NodeEntry:
    where = f"launch entry {index + 1}"
    if not isinstance(raw, Mapping):
        raise LaunchError(f"{where}: expected a mapping with a 'node:' key")
    unknown = set(raw) - _KEYS
    if unknown:
        raise LaunchError(
            f"{where}: unknown key(s) {', '.join(sorted(map(str, unknown)))} "
            f"(known: {', '.join(sorted(_KEYS))})"
        )
    target = raw.get("node")
    if not isinstance(target, str) or ":" not in target:
        raise LaunchError(f"{where}: 'node' must be module:attribute, got {target!r}")
    remap = raw.get("remap") or {}
    if isinstance(remap, Mapping):
        remaps = tuple(f"{k}:={v}" for k, v in remap.items())
    elif isinstance(remap, list) and all(isinstance(r, str) and ":=" in r for r in remap):
        remaps = tuple(remap)
    else:
        raise LaunchError(f"{where}: 'remap' must be a mapping or a list of 'from:=to'")
    parameters = raw.get("parameters") or {}
    if not isinstance(parameters, Mapping):
        raise LaunchError(f"{where}: 'parameters' must be a mapping of names to values")
    params_file = raw.get("params_file")
    if params_file is not None:
        path = Path(str(params_file))
        params_file = str(path if path.is_absolute() else base / path)
    args = raw.get("args") or []
    if not isinstance(args, list):
        raise LaunchError(f"{where}: 'args' must be a list of strings")
    on_error = raw.get("on_error", "raise")
    if on_error not in ("raise", "log"):
        raise LaunchError(f"{where}: 'on_error' must be raise or log")
    try:
        delay = float(raw.get("respawn_delay", 1.0))
    except (TypeError, ValueError):
        raise LaunchError(f"{where}: 'respawn_delay' must be a number of seconds") from None
    return NodeEntry(
        target=target,
        name=raw.get("name"),
        namespace=raw.get("namespace"),
        remaps=remaps,
        parameters=dict(parameters),
        params_file=params_file,
        respawn=bool(raw.get("respawn", False)),
        respawn_delay=delay,
        process=bool(raw.get("process", False)),
        args=tuple(str(a) for a in args),
        on_error=on_error,
    )


def parse_launch(path_or_text: str | os.PathLike[str], *, base: Path | None = None) -> LaunchFile:
    """Read a launch file (a path, or its YAML text with ``base`` for relative paths)."""
    text_given = isinstance(path_or_text, str) and "\n" in path_or_text
    if text_given:
        text, folder = str(path_or_text), base or Path.cwd()
    else:
        path = Path(path_or_text)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as error:
            raise LaunchError(f"cannot read launch file {str(path)!r}: {error.strerror}") from None
        folder = base or path.resolve().parent
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise LaunchError(f"the launch file is not valid YAML: {error}") from None
    lifecycle = None
    if isinstance(data, Mapping):
        lifecycle = _lifecycle_section(data.get("lifecycle"))
        data = data.get("nodes")
    if not isinstance(data, list) or not data:
        raise LaunchError("a launch file holds a 'nodes:' list (or a top-level list) of entries")
    entries = tuple(_entry(raw, i, folder) for i, raw in enumerate(data))
    return LaunchFile(entries, folder, lifecycle)


@dataclass(slots=True)
class LaunchReport:
    """What happened: crashes as ``(node name, reason)``, and how many restarts."""

    crashes: list[tuple[str, str]] = field(default_factory=list)
    restarts: int = 0


async def _run_in_process(
    entry: NodeEntry,
    base: Path,
    context: Context,
    report: LaunchReport,
    echo: Callable[[str], None],
) -> None:
    while True:
        try:
            nodes = load_nodes(entry.target, entry.argv(), base=base)
        except AioroboError as error:
            report.crashes.append((entry.label, str(error)))
            echo(f"[launch] cannot start {entry.label}: {error}")
            return
        label = ", ".join(n.fqn for n in nodes)
        try:
            async with anyio.create_task_group() as group:
                for node in nodes:
                    node.on_error = entry.on_error  # type: ignore[assignment]
                    node.bind(context)
                    group.start_soon(_hold, node)
        except Exception as error:  # a node failed: report it with its name
            reason = _reason(error)
            report.crashes.append((label, reason))
            again = f"; restarting in {entry.respawn_delay:g} s" if entry.respawn else ""
            echo(f"[launch] node {label} crashed: {reason}{again}")
            if not entry.respawn:
                return
            report.restarts += 1
            await anyio.sleep(entry.respawn_delay)
            continue
        return


def _reason(error: BaseException) -> str:
    while isinstance(error, BaseExceptionGroup) and len(error.exceptions) == 1:
        error = error.exceptions[0]
    return f"{type(error).__name__}: {error}"


async def _hold(node: Any) -> None:
    async with node:
        await anyio.sleep_forever()


async def _pump(
    stream: anyio.abc.ByteReceiveStream | None, prefix: str, write: Callable[[str], None]
) -> None:
    if stream is None:
        return
    buffered = b""
    async for chunk in stream:
        buffered += chunk
        *lines, buffered = buffered.split(b"\n")
        for line in lines:
            write(f"{prefix}{line.decode(errors='replace')}")
    if buffered:
        write(f"{prefix}{buffered.decode(errors='replace')}")


def child_command(entry: NodeEntry) -> list[str]:
    """The command line that runs one entry as a process (``aiorobo run``)."""
    return [sys.executable, "-m", "aiorobo.cli", "run", entry.target, *entry.argv()]


async def _run_process(
    entry: NodeEntry,
    base: Path,
    env: Mapping[str, str],
    report: LaunchReport,
    echo: Callable[[str], None],
) -> None:
    while True:
        command = child_command(entry)
        process = await anyio.open_process(command, cwd=base, env=dict(env))
        prefix = f"[{entry.label}] "
        try:
            async with anyio.create_task_group() as group:
                group.start_soon(_pump, process.stdout, prefix, echo)
                group.start_soon(_pump, process.stderr, prefix, echo)
                code = await process.wait()
        except BaseException:
            with anyio.CancelScope(shield=True):
                await _stop(process)
            raise
        if code == 0:
            echo(f"[launch] process {entry.label} (pid {process.pid}) finished cleanly")
            return
        reason = f"exit code {code}"
        report.crashes.append((entry.label, reason))
        again = f"; restarting in {entry.respawn_delay:g} s" if entry.respawn else ""
        echo(f"[launch] process {entry.label} (pid {process.pid}) died: {reason}{again}")
        if not entry.respawn:
            return
        report.restarts += 1
        await anyio.sleep(entry.respawn_delay)


async def _stop(process: anyio.abc.Process) -> None:
    if process.returncode is not None:
        return
    process.send_signal(signal.SIGINT)
    with anyio.move_on_after(STOP_GRACE):
        await process.wait()
        return
    process.kill()
    await process.wait()


def _child_env(base: Path) -> dict[str, str]:
    env = dict(os.environ)
    paths = [str(Path.cwd()), str(base), env.get("PYTHONPATH", "")]
    env["PYTHONPATH"] = os.pathsep.join(p for p in paths if p)
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


async def run_launch(
    launch: LaunchFile,
    *,
    context: Context | None = None,
    duration: float | None = None,
    echo: Callable[[str], None] = print,
    handle_signals: bool = True,
    env: Mapping[str, str] | None = None,
    stop: anyio.Event | None = None,
) -> LaunchReport:
    """Run every entry until SIGINT/SIGTERM, ``duration`` seconds, ``stop`` is set, or until
    all have ended.

    In-process entries share ``context`` (by default a new one from the environment);
    ``process: true`` entries run as ``aiorobo run`` children with ``env``.
    """
    report = LaunchReport()
    context = context if context is not None else Context()
    child_env = dict(env) if env is not None else _child_env(launch.base)
    managers: list[Any] = []

    async def bring_down() -> None:
        from aiorobo.lifecycle import LifecycleError

        for manager in managers:
            try:
                await manager.shutdown()
            except LifecycleError as error:
                echo(f"[launch] lifecycle: bringing the nodes down: {error}")

    async with context, anyio.create_task_group() as group:
        async with anyio.create_task_group() as nodes:
            # signals are caught before any node starts, so an early Ctrl-C is not lost
            await group.start(
                _stop_after, nodes.cancel_scope, duration, handle_signals, echo, bring_down, stop
            )
            if launch.lifecycle is not None:
                group.start_soon(_manage, launch.lifecycle, context, report, echo, managers)
            for entry in launch.nodes:
                if entry.process:
                    nodes.start_soon(_run_process, entry, launch.base, child_env, report, echo)
                else:
                    nodes.start_soon(_run_in_process, entry, launch.base, context, report, echo)
        group.cancel_scope.cancel()
    return report


async def _manage(
    section: LifecycleSection,
    context: Context,
    report: LaunchReport,
    echo: Callable[[str], None],
    managers: list[Any],
) -> None:
    """The ``lifecycle:`` section: a manager node that brings the managed nodes up."""
    import aiorobo
    from aiorobo.lifecycle import LifecycleError, LifecycleManager

    async with aiorobo.Node("lifecycle_manager", context=context) as node:
        manager = LifecycleManager(node, section.nodes, timeout=section.timeout)
        managers.append(manager)
        if section.autostart:
            try:
                await manager.startup()
            except LifecycleError as error:
                report.crashes.append(("lifecycle_manager", str(error)))
                echo(f"[launch] lifecycle bring-up failed: {error}")
            else:
                echo(f"[launch] lifecycle: {', '.join(section.nodes)} active")
        await anyio.sleep_forever()


async def _stop_after(
    scope: anyio.CancelScope,
    duration: float | None,
    handle_signals: bool,
    echo: Callable[[str], None],
    before_stop: Callable[[], Awaitable[None]] | None = None,
    stop: anyio.Event | None = None,
    *,
    task_status: anyio.abc.TaskStatus[None] = anyio.TASK_STATUS_IGNORED,
) -> None:
    async with anyio.create_task_group() as watching:
        if stop is not None:
            watching.start_soon(_cancel_when_set, stop, watching.cancel_scope)
        with anyio.move_on_after(duration):
            if handle_signals:
                with anyio.open_signal_receiver(signal.SIGINT, signal.SIGTERM) as signals:
                    task_status.started()
                    async for signum in signals:
                        echo(f"[launch] {signal.Signals(signum).name}: stopping every node")
                        break
            else:
                task_status.started()
                await anyio.sleep_forever()
        watching.cancel_scope.cancel()
    if before_stop is not None:  # managed nodes come down in order before the nodes stop
        with anyio.CancelScope(shield=True):
            await before_stop()
    scope.cancel()


async def _cancel_when_set(event: anyio.Event, scope: anyio.CancelScope) -> None:
    await event.wait()
    scope.cancel()
