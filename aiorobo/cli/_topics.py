"""`aiorobo topic list | info | type | find | echo | hz | bw | delay | pub`."""

from __future__ import annotations

import sys
from typing import Any

import anyio
import typer

from aiorobo.cli._common import (
    CliError,
    fail,
    introspection_node,
    run_command,
    say,
    until_interrupted,
)
from aiorobo.cli._shared import (
    endpoint_lines,
    interface,
    interface_on_graph,
    matching_qos,
    resolve,
    settle,
    types_of_topic,
    wait_for,
)

topic_app = typer.Typer(help="Topics: list, info, type, find, echo, hz, bw, delay, pub.")

_TIMEOUT_HELP = "Give up after this many seconds of waiting (exit code 1)."


def _known_topic(node: Any, topic: str) -> list[str]:
    types = types_of_topic(node, topic)
    if topic not in node.graph.topic_names_and_types():
        from aiorobo.tools.introspection import topic_names_and_types

        known = ", ".join(topic_names_and_types(node)) or "none"
        raise CliError(f"unknown topic {topic} (known topics: {known})")
    return types


@topic_app.command("list")
def topic_list(
    show_types: bool = typer.Option(False, "-t", "--show-types", help="Show each topic's type."),
    include_hidden: bool = typer.Option(False, "-a", "--all", help="Include hidden topics."),
) -> None:
    """List the topics of the graph.

    Example: aiorobo topic list -t
    """
    from aiorobo.tools.introspection import topic_names_and_types

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            for name, types in topic_names_and_types(node, include_hidden=include_hidden).items():
                print(f"{name} [{', '.join(types)}]" if show_types else name)

    run_command(main)


@topic_app.command("info")
def topic_info(
    topic: str = typer.Argument(..., help="The topic name."),
    verbose: bool = typer.Option(False, "-v", "--verbose", help="Every endpoint with its QoS."),
) -> None:
    """Show a topic's type and its publishers and subscriptions.

    Example: aiorobo topic info /chatter -v
    """

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            name = resolve(node, topic)
            types = _known_topic(node, name)
            publishers = node.graph.publishers(name)
            subscriptions = [s for s in node.graph.subscriptions(name) if s.node_fqn != node.fqn]
            print(f"Type: {', '.join(types)}")
            print(f"Publisher count: {len(publishers)}")
            if verbose:
                print()
                for endpoint in publishers:
                    print("\n".join(endpoint_lines(endpoint)))
            print(f"Subscription count: {len(subscriptions)}")
            if verbose:
                print()
                for endpoint in subscriptions:
                    print("\n".join(endpoint_lines(endpoint)))

    run_command(main)


@topic_app.command("type")
def topic_type(topic: str = typer.Argument(..., help="The topic name.")) -> None:
    """Print a topic's type.

    Example: aiorobo topic type /chatter
    """

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            for type_name in _known_topic(node, resolve(node, topic)):
                print(type_name)

    run_command(main)


@topic_app.command("find")
def topic_find(
    type_name: str = typer.Argument(..., help="A message type, e.g. std_msgs/msg/String."),
) -> None:
    """List the topics that carry a type.

    Example: aiorobo topic find std_msgs/msg/String
    """
    from aiorobo.tools.introspection import find_by_type, topic_names_and_types

    async def main() -> None:
        interface(type_name)
        async with introspection_node() as node:
            await settle(node)
            for name in find_by_type(topic_names_and_types(node), type_name):
                print(name)

    run_command(main)


async def _topic_type(node: Any, topic: str, type_name: str | None, timeout: float | None) -> Any:
    """The class to decode ``topic`` with: the one given, or the publishers' type once one
    appears."""
    if type_name:
        return await interface_on_graph(node, type_name)
    await wait_for(
        f"a publisher on {topic}", lambda: node.graph.count_publishers(topic) > 0, node, timeout
    )
    types = sorted({p.type_name for p in node.graph.publishers(topic)})
    if len(types) > 1:
        raise CliError(f"{topic} carries several types ({', '.join(types)}): give one")
    return await interface_on_graph(node, types[0])


@topic_app.command("echo")
def topic_echo(
    topic: str = typer.Argument(..., help="The topic name."),
    type_name: str = typer.Argument(None, help="The message type (default: the publishers')."),
    once: bool = typer.Option(False, "--once", help="Print one message and exit."),
    count: int = typer.Option(None, "--count", help="Exit after this many messages."),
    field: str = typer.Option(None, "--field", help="Print one field only, e.g. header.stamp."),
    as_csv: bool = typer.Option(False, "--csv", help="One CSV row per message."),
    as_json: bool = typer.Option(False, "--json", help="One JSON object per line."),
    full: bool = typer.Option(False, "--full", help="Print arrays in full."),
    timeout: float = typer.Option(None, help=_TIMEOUT_HELP),
    duration: float = typer.Option(None, help="Exit after this many seconds."),
) -> None:
    """Print the messages of a topic as YAML documents (or CSV / JSON lines).

    Example: aiorobo topic echo /chatter --once
    """
    from aiorobo.tools.echo import EchoFormatter

    if as_csv and as_json:
        fail("choose one of --csv and --json")
    formatter = EchoFormatter("csv" if as_csv else "json" if as_json else "yaml", field, full)
    limit = 1 if once else count

    async def main() -> None:
        async with introspection_node() as node:
            await settle(node)
            name = resolve(node, topic)
            msg_type = await _topic_type(node, name, type_name, timeout)
            qos = matching_qos(node.graph.publishers(name))
            sub = node.create_subscription(msg_type, name, qos=qos)
            if sub.publisher_count == 0:
                await _matched(sub, name, timeout)
            shown = 0

            async def show() -> None:
                nonlocal shown
                async for msg in _first_within(sub, timeout, f"a message on {name}"):
                    _write(formatter.format(msg))
                    shown += 1
                    if limit is not None and shown >= limit:
                        return

            await until_interrupted(show, duration=duration)

    run_command(main)


async def _matched(sub: Any, name: str, timeout: float | None) -> None:
    """Wait for the subscription to match a publisher (on its own match events: on DDS the
    match comes after the graph shows the publisher)."""
    from aiorobo.cli._common import CliTimeout

    say(f"waiting for a publisher on {name}...")
    if not await sub.wait_for_publishers(1, timeout=timeout):
        raise CliTimeout(f"timed out after {timeout:g} s waiting for a publisher on {name}")


async def _first_within(sub: Any, timeout: float | None, what: str) -> Any:
    """The subscription's messages; CliTimeout if the first does not come within ``timeout``."""
    from aiorobo.cli._common import CliTimeout

    with anyio.move_on_after(timeout) as scope:
        first = await sub.receive()
    if scope.cancelled_caught:
        raise CliTimeout(f"timed out after {timeout:g} s waiting for {what}")
    yield first
    async for msg in sub:
        yield msg


def _write(text: str) -> None:
    sys.stdout.write(text)
    sys.stdout.flush()


def _stats_command(kind: str) -> Any:
    def command(
        topic: str = typer.Argument(..., help="The topic name."),
        window: int = typer.Option(10_000, "-w", "--window", help="Messages in the window."),
        count: int = typer.Option(None, "--count", help="Stop after this many messages."),
        duration: float = typer.Option(None, help="Stop after this many seconds."),
        timeout: float = typer.Option(None, help=_TIMEOUT_HELP),
    ) -> None:
        from aiorobo.cli._stats import run_stats

        run_command(lambda: run_stats(kind, topic, window, count, duration, timeout))

    what = {"hz": "rate", "bw": "bandwidth", "delay": "delay (receive time - header.stamp)"}
    command.__doc__ = (
        f"Measure a topic's {what[kind]} live; Ctrl-C prints the summary.\n\n"
        f"Example: aiorobo topic {kind} /chatter -w 100 --duration 5"
    )
    return command


for _kind in ("hz", "bw", "delay"):
    topic_app.command(_kind)(_stats_command(_kind))


@topic_app.command("pub")
def topic_pub(
    topic: str = typer.Argument(..., help="The topic name."),
    type_name: str = typer.Argument(..., help="The message type, e.g. std_msgs/msg/String."),
    values: str = typer.Argument("{}", help="The message as YAML, e.g. '{data: hello}'."),
    rate: float = typer.Option(1.0, "-r", "--rate", help="Messages per second."),
    once: bool = typer.Option(False, "-1", "--once", help="Publish one message and exit."),
    times: int = typer.Option(None, "-t", "--times", help="Publish this many and exit."),
    wait_subscribers: int = typer.Option(
        None, "-w", "--wait-matching-subscriptions", help="Wait for this many subscriptions first."
    ),
    timeout: float = typer.Option(None, help=_TIMEOUT_HELP),
    duration: float = typer.Option(None, help="Exit after this many seconds."),
) -> None:
    """Publish a message given as YAML, repeatedly or a number of times.

    Example: aiorobo topic pub /chatter std_msgs/msg/String '{data: hello}' --once
    """
    from aiorobo.tools.yaml_messages import message_maker

    msg_type = _run_or_fail(lambda: interface(type_name))
    make, stamped = _run_or_fail(lambda: message_maker(msg_type, values))
    message = make(0)
    total = 1 if once else times
    wanted = wait_subscribers if wait_subscribers is not None else (1 if total else 0)
    if rate <= 0:
        fail("--rate must be positive")

    async def main() -> None:
        async with introspection_node() as node:
            name = resolve(node, topic)
            pub = node.create_publisher(msg_type, name)

            def same_type_only() -> bool:
                """Refuse a topic that carries another type (CliError), rather than waiting
                for subscriptions that will never match."""
                others = sorted(set(types_of_topic(node, name)) - {pub.info.type_name})
                if others:
                    raise CliError(
                        f"{name} carries {', '.join(others)}, not {pub.info.type_name}: "
                        f"publish that type (see `aiorobo topic info {name} -v`)"
                    )
                return True

            if wanted:
                await wait_for(
                    f"{wanted} subscription(s) on {name}",
                    lambda: same_type_only() and pub.subscription_count >= wanted,
                    node,
                    timeout,
                )

            async def publish() -> None:
                sent = 0
                async for _ in node.rate(rate):
                    same_type_only()
                    each = make(node.clock.now_ns()) if stamped else message.model_copy()
                    await pub.publish(each)
                    sent += 1
                    say(f"publishing #{sent}: {each!r}")
                    if total is not None and sent >= total:
                        await anyio.sleep(0.2)  # let the transport deliver before closing
                        return

            await until_interrupted(publish, duration=duration)

    run_command(main)


def _run_or_fail(fn: Any) -> Any:
    try:
        return fn()
    except CliError as error:
        fail(str(error))
    except Exception as error:
        from aiorobo import AioroboError

        if isinstance(error, AioroboError):
            fail(" ".join(str(error).split()))
        raise
