"""`aiorobo topic hz | bw | delay`: live statistics (rich) and a final summary."""

from __future__ import annotations

import sys
import time
from typing import Any

import anyio

from aiorobo.cli._common import introspection_node, say, until_interrupted
from aiorobo.cli._shared import interface_on_graph, resolve, settle, wait_for

#: how often the live display (or, without a terminal, a plain line) updates
UPDATE_PERIOD = 1.0


async def run_stats(
    kind: str,
    topic: str,
    window: int,
    count: int | None,
    duration: float | None,
    timeout: float | None,
) -> None:
    """Measure ``kind`` (hz, bw, delay) on ``topic`` until count/duration/Ctrl-C."""
    from aiorobo.tools.topic_stats import make_meter, measure

    meter = make_meter(kind, window)  # type: ignore[arg-type]
    async with introspection_node() as node:
        await settle(node)
        name = resolve(node, topic)
        await wait_for(
            f"a publisher on {name}", lambda: node.graph.count_publishers(name) > 0, node, timeout
        )
        types = sorted({p.type_name for p in node.graph.publishers(name)})
        msg_type = _local_type(types[0]) if len(types) == 1 else None
        if kind == "delay" and msg_type is None:
            # delay must decode: the graph describes a type unknown here, or a clear error
            msg_type = await interface_on_graph(node, types[0])
        elif msg_type is None and len(types) == 1:
            msg_type = await _described_type(node, name, types[0])
        started = time.monotonic()
        say(f"subscribed to {name}")
        live = _Display(sys.stdout.isatty())

        async def work() -> None:
            async with anyio.create_task_group() as group:
                group.start_soon(_refresh, live, meter)
                await measure(node, name, meter, count=count, msg_type=msg_type)
                group.cancel_scope.cancel()

        with live:
            await until_interrupted(work, duration=duration)
        elapsed = time.monotonic() - started
        summary = meter.summary()
        print(f"summary: {meter.count} messages in {elapsed:.1f} s")
        if summary is None:
            print("not enough messages for statistics")
            if kind == "delay" and getattr(meter, "without_header", False):
                print("the messages have no header.stamp")
        else:
            print(summary)
        sys.stdout.flush()


def _local_type(type_name: str) -> Any:
    """The class of ``type_name`` when it is known here (else None: raw bytes are read)."""
    from aiorobo import InterfaceError, get_interface

    try:
        return get_interface(type_name)
    except InterfaceError:
        return None


#: how long hz/bw wait for a publishing node to describe a type unknown here
DESCRIBE_TIMEOUT = 10.0


async def _described_type(node: Any, topic: str, type_name: str) -> Any:
    """hz/bw on a type unknown here: the class described by a publishing node (its
    ``~/get_type_description``), as echo builds it; None (raw messages are counted, which
    rate and bandwidth need no decoding for) when no publisher of ``topic`` serves one or
    the description fails."""
    from aiorobo.cli._common import CliError

    services = node.graph.service_names_and_types()
    describers = {
        p.node_fqn
        for p in node.graph.publishers(topic)
        if f"{p.node_fqn}/get_type_description" in services
    }
    if not describers:
        say(f"{type_name} is unknown here and no publisher describes it: counting raw messages")
        return None
    try:
        found = await interface_on_graph(node, type_name, timeout=DESCRIBE_TIMEOUT)
    except CliError as error:
        say(f"{error}: counting raw messages")
        return None
    say(f"{type_name} is unknown here: built from the description the graph served")
    return found


async def _refresh(live: _Display, meter: Any) -> None:
    while True:
        await anyio.sleep(UPDATE_PERIOD)
        summary = meter.summary()
        if summary is not None:
            live.update(str(summary))


class _Display:
    """A rich Live panel on a terminal; plain lines otherwise (pipes, tests)."""

    def __init__(self, terminal: bool) -> None:
        self.terminal = terminal
        self._live: Any = None

    def __enter__(self) -> _Display:
        if self.terminal:
            from rich.live import Live
            from rich.text import Text

            self._live = Live(Text("waiting for messages..."), refresh_per_second=4)
            self._live.__enter__()
        return self

    def update(self, text: str) -> None:
        if self._live is not None:
            from rich.text import Text

            self._live.update(Text(text))
        else:
            print(text, flush=True)

    def __exit__(self, *exc: object) -> None:
        if self._live is not None:
            self._live.__exit__(None, None, None)
