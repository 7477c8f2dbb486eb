"""Waiting helpers: each waits on the wall clock with a timeout and fails readably."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import anyio

from aiorobo._errors import AioroboError

if TYPE_CHECKING:
    from aiorobo._publisher import Publisher
    from aiorobo._service import Client
from aiorobo._subscription import Subscription

__all__ = [
    "DEFAULT_TIMEOUT",
    "WAIT_UNTIL_TIMEOUT",
    "assert_service_answers",
    "collect_messages",
    "next_message",
    "wait_for_publishers",
    "wait_for_subscribers",
    "wait_until",
]

M = TypeVar("M")

#: The timeout of every helper unless given: generous for CI, short enough to fail fast.
DEFAULT_TIMEOUT = 1.0
#: The timeout of :func:`wait_until` unless given: a bound for a loaded machine, not a target.
WAIT_UNTIL_TIMEOUT = 30.0


def _seconds(timeout: float) -> str:
    return f"{float(timeout)!r} s"


async def next_message(sub: Subscription[M], *, timeout: float = DEFAULT_TIMEOUT) -> M:
    """The next message of ``sub``, waiting at most ``timeout`` seconds (wall clock).

    Fails with ``AssertionError("no message on /chatter within 1.0 s; publishers: 0")``.
    """
    with anyio.move_on_after(timeout):
        return await sub.receive()
    raise AssertionError(
        f"no message on {sub.topic} within {_seconds(timeout)}; publishers: {sub.publisher_count}"
    )


async def collect_messages(
    sub: Subscription[M], count: int, *, timeout: float = DEFAULT_TIMEOUT
) -> list[M]:
    """The next ``count`` messages of ``sub``, all within ``timeout`` seconds (wall clock).

    Fails with ``AssertionError("got 2 of 5 messages on /chatter within 1.0 s; publishers: 1;
    dropped: 0")``.
    """
    if count < 0:
        raise ValueError(f"count must be >= 0, not {count}")
    got: list[M] = []
    with anyio.move_on_after(timeout):
        while len(got) < count:
            got.append(await sub.receive())
        return got
    stats = sub.statistics()
    raise AssertionError(
        f"got {len(got)} of {count} messages on {sub.topic} within {_seconds(timeout)}; "
        f"publishers: {stats.publishers}; dropped: {stats.dropped}"
    )


async def assert_service_answers(
    client: Client[Any], request: Any = None, *, timeout: float = DEFAULT_TIMEOUT
) -> Any:
    """Call the service of ``client`` with ``request`` (a default ``Request`` if None) and
    return the response; fails with a readable ``AssertionError`` when no server answers in
    ``timeout`` seconds or the handler raised."""
    if request is None:
        request = client.request_type()
    try:
        return await client.call(request, timeout=timeout)
    except AioroboError as exc:
        servers = 1 if client.service_is_ready() else 0
        raise AssertionError(
            f"service {client.service_name} did not answer: {exc} (servers: {servers})"
        ) from exc


async def wait_for_publishers(
    sub: Subscription[Any], count: int = 1, *, timeout: float = DEFAULT_TIMEOUT
) -> None:
    """Wait until ``sub`` has ``count`` matched publishers; readable failure on timeout."""
    if not await sub.wait_for_publishers(count, timeout=timeout):
        raise AssertionError(
            f"{sub.publisher_count} of {count} publishers matched on {sub.topic} "
            f"within {_seconds(timeout)}"
        )


async def wait_for_subscribers(
    pub: Publisher[Any], count: int = 1, *, timeout: float = DEFAULT_TIMEOUT
) -> None:
    """Wait until ``pub`` has ``count`` matched subscriptions; readable failure on timeout."""
    if not await pub.wait_for_subscribers(count, timeout=timeout):
        raise AssertionError(
            f"{pub.subscription_count} of {count} subscriptions matched on {pub.topic} "
            f"within {_seconds(timeout)}"
        )


async def wait_until(
    condition: Callable[[], object],
    *,
    timeout: float = WAIT_UNTIL_TIMEOUT,
    what: str | None = None,
    interval: float = 0.005,
) -> None:
    """Wait until ``condition()`` is true (checked at once, then every ``interval`` seconds),
    for what no event exists to wait on (a counter, another process's state).

    Fails with ``AssertionError("not true within 30.0 s: <what>")`` (``what`` defaults to the
    condition's name or source).
    """
    with anyio.move_on_after(timeout):
        while not condition():
            await anyio.sleep(interval)
        return
    label = what or getattr(condition, "__qualname__", repr(condition))
    raise AssertionError(f"not true within {_seconds(timeout)}: {label}")
