"""What the node's decorators expect of the functions they decorate, checked when a handler
is declared: a mistake is a TypeError that names the function and the expected shape, not a
failure when the node starts or a handler that never runs."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

__all__ = ["check_handler"]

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


def check_handler(kind: str, fn: Callable[..., Any]) -> None:
    """Refuse, when it is declared, a function that a decorator of ``kind`` cannot run: a
    TypeError naming the function and what is expected."""
    name = getattr(fn, "__qualname__", repr(fn))
    problem = _handler_problem(kind, fn)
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
