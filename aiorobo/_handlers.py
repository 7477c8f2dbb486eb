"""Handlers: what the node's decorators expect of the functions they decorate, and the same
decorators for methods of a node class.

A mistake is caught when a handler is declared: a TypeError that names the function and the
expected shape, not a failure when the node starts or a handler that never runs.

In a ``class Talker(Node)``, methods take the module-level decorators::

    class Talker(Node):
        def __init__(self):
            super().__init__("talker")

        @aiorobo.publisher(String, "chatter")
        async def chatter(self):
            async for n in self.rate(1.0):
                yield String(data=f"Hello {n}")

Each instance declares its marked methods, bound to it, as ``@node.publisher`` would.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from typing import Any, TypeVar

from aiorobo.qos import QoS

__all__ = [
    "action",
    "check_handler",
    "declared_methods",
    "publisher",
    "service",
    "subscription",
    "task",
    "timer",
]

F = TypeVar("F", bound=Callable[..., Any])
#: the attribute that marks a decorated method: ``(kind, args)``
_MARK = "__aiorobo_declaration__"

#: what each decorator expects of the function it decorates
_HANDLER_SHAPES = {
    "publisher": "an async generator (each yield is published) or `async def f(publisher)`",
    "subscription": "`async def f(messages)`, taking the subscription",
    "service": "`async def f(request)` returning the response",
    "action": "an async generator `async def execute(goal)` yielding Feedback, then a Result",
    "task": "`async def f()`",
    "timer": "a function or `async def` taking no argument",
}


def _positional_count(fn: Callable[..., Any]) -> tuple[int, int] | None:
    """(required, maximum) positional arguments of ``fn``; None when it cannot be told."""
    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return None
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if any(p.kind is p.VAR_POSITIONAL for p in params):
        return (sum(p.default is p.empty for p in positional), 1 << 30)
    return (sum(p.default is p.empty for p in positional), len(positional))


def check_handler(kind: str, fn: Callable[..., Any], *, method: bool = False) -> None:
    """Refuse, when it is declared, a function that a decorator of ``kind`` cannot run: a
    TypeError naming the function and what is expected (``method``: ``fn`` is a method that
    will be called bound, so its first argument is not counted)."""
    name = getattr(fn, "__qualname__", repr(fn))
    shape = functools.partial(fn, None) if method and callable(fn) else fn
    problem = _handler_problem(kind, shape)
    if problem:
        raise TypeError(f"@node.{kind} on {name}: {problem}; expected {_HANDLER_SHAPES[kind]}")


def _handler_problem(kind: str, fn: Callable[..., Any]) -> str | None:
    if not callable(fn):
        return "not a function"
    is_gen = inspect.isasyncgenfunction(fn)
    is_coro = inspect.iscoroutinefunction(fn)
    counts = _positional_count(fn)

    def takes(n: int) -> bool:
        return counts is None or counts[0] <= n <= counts[1]

    if kind == "publisher":
        if not (is_gen or is_coro):
            return "not an async function"
        if is_coro and not takes(1):
            return "an `async def` that does not yield must take the publisher argument"
        if is_gen and not (takes(0) or takes(1)):
            return "takes more than the publisher argument"
    elif kind == "subscription":
        if not (is_gen or is_coro):
            return "not an async function"
        if not takes(1):
            return "it must take one argument, the subscription (an async iterator of messages)"
    elif kind == "action":
        if not is_gen:
            return "not an async generator (it must yield Feedback and then one Result)"
        if not takes(1):
            return "it must take one argument, the goal"
    elif kind == "service":
        if not (is_gen or is_coro):
            return "not an async function"
        if not takes(1):
            return "it must take one argument, the request"
    elif kind == "task":
        if not (is_gen or is_coro):
            return "not an async function"
        if not takes(0):
            return "it must take no argument"
    elif kind == "timer" and not takes(0):
        return "it must take no argument"
    return None


# -- decorators for methods of node classes ----------------------------------------------------


def _mark(kind: str, args: tuple[Any, ...]) -> Callable[[F], F]:
    def decorator(fn: F) -> F:
        check_handler(kind, fn, method=True)
        setattr(fn, _MARK, (kind, args))
        return fn

    return decorator


def publisher(msg_type: Any, topic: str, *, qos: QoS | int | None = None) -> Callable[[F], F]:
    """``@node.publisher`` for a method of a node class (an async generator, or
    ``async def f(self, publisher)``)."""
    return _mark("publisher", (msg_type, topic, qos))


def subscription(msg_type: Any, topic: str, *, qos: QoS | int | None = None) -> Callable[[F], F]:
    """``@node.subscription`` for a method of a node class: ``async def f(self, messages)``."""
    return _mark("subscription", (msg_type, topic, qos))


def timer(period: float) -> Callable[[F], F]:
    """``@node.timer`` for a method of a node class: ``def f(self)`` or ``async def``."""
    return _mark("timer", (period,))


def task() -> Callable[[F], F]:
    """``@node.task`` for a method of a node class: ``async def f(self)``."""
    return _mark("task", ())


def service(
    srv_type: Any, name: str, *, qos: QoS | int | None = None, concurrency: int = 16
) -> Callable[[F], F]:
    """``@node.service`` for a method of a node class: ``async def f(self, request)``."""
    return _mark("service", (srv_type, name, qos, concurrency))


def action(action_type: Any, name: str, **options: Any) -> Callable[[F], F]:
    """``@node.action`` for a method of a node class: an async generator
    ``async def execute(self, goal)``."""
    return _mark("action", (action_type, name, options))


def declared_methods(obj: object) -> list[tuple[str, tuple[Any, ...], Callable[..., Any]]]:
    """``(kind, args, bound method)`` for every method of ``obj``'s class marked by these
    decorators, base classes first, in the order they were defined."""
    found: dict[str, tuple[str, tuple[Any, ...]]] = {}
    for klass in reversed(type(obj).__mro__):
        for attr, value in vars(klass).items():
            mark = getattr(value, _MARK, None)
            if mark is not None:
                found[attr] = mark
            elif attr in found:
                del found[attr]  # overridden without the decorator
    return [(kind, args, getattr(obj, attr)) for attr, (kind, args) in found.items()]
