"""aiorobo's pytest plugin (registered as the ``pytest11`` entry point ``aiorobo``).

Fixtures, usable from pytest-asyncio suites (strict and auto mode) and from
``@pytest.mark.anyio`` tests (asyncio and trio) alike, because none of them is an async
fixture: contexts are created synchronously, bind when their first node starts, and are closed
at the end of the test *inside the test's own event loop* (the test function is wrapped).

- ``robo_context``: a fresh, isolated :class:`~aiorobo.Context` per test (memory transport by
  default; uses ``virtual_clock`` when the test asks for it too);
- ``make_node`` (alias ``node_factory``): ``make_node("talker", namespace="", **options)``
  builds a :class:`~aiorobo.Node` bound to ``robo_context``;
- ``virtual_clock``: a :class:`~aiorobo.testing.VirtualClock`;
- ``robo_transport``: the transport name ``robo_context`` uses; ``@pytest.mark.aiorobo_transports
  ("memory", "zenoh")`` runs a test once per transport, ``--aiorobo-transport=zenoh`` changes
  the default of a whole run;
- ``zenoh_router``: a loopback Zenoh router on a free port (session scope; multicast scouting
  off), started and stopped by the fixture; ``zenoh_context``: a context connected to it.

- ``faults``: a :class:`~aiorobo.testing.Faults` plane for the test (entered in the test's
  event loop); ``robo_context`` / ``make_node`` then run on it (on ``virtual_clock`` too when
  the test asks for it), and ``@pytest.mark.aiorobo_faults(topic="/scan", loss=0.1, seed=1)``
  applies a rule (``topic=``, ``service=`` or ``node=``, with the effects of
  :meth:`~aiorobo.testing.Faults.topic`) before the test body runs. A failing test's report
  shows the faults in force and their history;
- ``--aiorobo-record-failures DIR``: the contexts of ``robo_context`` / ``make_node`` /
  ``faults`` record every message, and a failing test writes them (with the injected faults on
  ``/aiorobo/faults``) as an MCAP bag in ``DIR/<test name>/``; a passing test writes nothing.

Zenoh fixtures skip the test when the Zenoh transport is not installed.
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import os
import re
import warnings
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:  # imported lazily: loading the plugin must not import aiorobo's core
    from aiorobo._context import Context
    from aiorobo._node import Node
    from aiorobo.testing import Faults, VirtualClock

__all__ = [
    "faults",
    "make_node",
    "node_factory",
    "robo_context",
    "robo_transport",
    "virtual_clock",
    "zenoh_context",
    "zenoh_router",
]

_CONTEXTS = pytest.StashKey["list[Context]"]()
_WRAPPED = pytest.StashKey[bool]()
_FAULTS = pytest.StashKey["dict[str, Faults]"]()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("aiorobo")
    group.addoption(
        "--aiorobo-transport",
        default=None,
        help="transport of the robo_context fixture (memory, memory+cdr, zenoh); default memory",
    )
    group.addoption(
        "--aiorobo-record-failures",
        default=None,
        metavar="DIR",
        help="write an MCAP bag of every message of each failing test (its robo_context / "
        "make_node / faults contexts) into DIR/<test name>/",
    )


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        "aiorobo_transports(*names): run the test once per aiorobo transport "
        "(robo_context / make_node use it), e.g. aiorobo_transports('memory', 'zenoh')",
    )
    config.addinivalue_line(
        "markers",
        "aiorobo_faults(topic=|service=|node=, **effects): inject a fault rule into the test's "
        "aiorobo contexts, e.g. aiorobo_faults(topic='/scan', loss=0.1, seed=1)",
    )


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    marker = metafunc.definition.get_closest_marker("aiorobo_transports")
    if marker is not None and "robo_transport" in metafunc.fixturenames:
        names = list(marker.args) or ["memory", "zenoh"]
        metafunc.parametrize("robo_transport", names, indirect=True, ids=names)


def zenoh_available() -> str | None:
    """None if the Zenoh transport imports; else why not."""
    try:
        import aiorobo.transport.zenoh as module
    except ImportError as exc:
        return f"the zenoh transport is not available ({exc})"
    if not hasattr(module, "ZenohTransport"):
        return "the zenoh transport is not available (aiorobo.transport.zenoh has no transport yet)"
    return None


# -- closing contexts inside the test's event loop -------------------------------------------


def _register(item: pytest.Item, ctx: Context) -> None:
    """Remember ``ctx`` for closing at the end of the test, in the test's event loop."""
    item.stash.setdefault(_CONTEXTS, []).append(ctx)
    if item.stash.get(_WRAPPED, False) or not isinstance(item, pytest.Function):
        return
    original = item.obj
    if not inspect.iscoroutinefunction(original) or hasattr(original, "hypothesis"):
        return
    contexts = item.stash[_CONTEXTS]

    import anyio

    @functools.wraps(original)
    async def test_then_close_contexts(*args: Any, **kwargs: Any) -> Any:
        async with contextlib.AsyncExitStack() as planes:
            for plane in item.stash.get(_FAULTS, {}).values():
                await planes.enter_async_context(plane)
                _apply_fault_markers(item, plane)
            try:
                return await original(*args, **kwargs)
            except BaseException:
                for plane in item.stash.get(_FAULTS, {}).values():
                    plane.snapshot_failure()
                raise
            finally:
                with anyio.CancelScope(shield=True):
                    for context in reversed(contexts):
                        await context.aclose()

    item.obj = test_then_close_contexts
    item.stash[_WRAPPED] = True


def _finish(ctx: Context) -> None:
    """Teardown of a context the test's event loop did not close (a sync test)."""
    if ctx.closed:
        return
    if ctx.nodes:
        warnings.warn(
            f"aiorobo: nodes still running after the test: "
            f"{', '.join(n.fqn for n in ctx.nodes)}; close them (async with node:) in the test",
            stacklevel=1,
        )
        return
    import anyio

    anyio.run(ctx.aclose)


# -- fixtures ----------------------------------------------------------------------------------


@pytest.fixture
def virtual_clock() -> VirtualClock:
    """A :class:`VirtualClock` (time moves only by ``await clock.advance(seconds)``).

    When a test asks for it and for ``robo_context``, the context runs on this clock."""
    from aiorobo.testing import VirtualClock

    return VirtualClock()


@pytest.fixture
def faults(request: pytest.FixtureRequest, robo_transport: str) -> Faults:
    """The test's :class:`~aiorobo.testing.Faults` plane (over ``robo_transport``; on
    ``virtual_clock`` when the test asks for it); ``robo_context`` and ``make_node`` run on it."""
    request.getfixturevalue("robo_context")  # creates the plane and enters it in the test
    plane: Faults = request.node.stash[_FAULTS][robo_transport]
    return plane


@pytest.fixture
def robo_transport(request: pytest.FixtureRequest) -> str:
    """The transport name of ``robo_context`` (``memory`` unless parametrized)."""
    name = getattr(request, "param", None) or request.config.getoption("--aiorobo-transport")
    name = str(name or "memory")
    if name == "zenoh":
        reason = zenoh_available()
        if reason is not None:
            pytest.skip(reason)
    return name


def _wants_faults(request: pytest.FixtureRequest) -> bool:
    return (
        "faults" in request.fixturenames
        or request.node.get_closest_marker("aiorobo_faults") is not None
        or bool(request.config.getoption("--aiorobo-record-failures"))
    )


def _context_for(request: pytest.FixtureRequest, transport: str) -> Context:
    clock = None
    if "virtual_clock" in request.fixturenames:
        clock = request.getfixturevalue("virtual_clock")
    options: dict[str, Any] = {}
    if transport == "zenoh":
        endpoint = request.getfixturevalue("zenoh_router")
        options = {"connect": [endpoint], "listen": ["tcp/127.0.0.1:0"]}
    if _wants_faults(request):
        return _faults_for(request, transport, clock, options).context()
    from aiorobo._context import Context

    return Context(transport=transport, clock=clock, **options)


def _faults_for(
    request: pytest.FixtureRequest, transport: str, clock: Any, options: dict[str, Any]
) -> Faults:
    """The test's fault plane over ``transport`` (one per transport, entered by the test's
    wrapper in its event loop)."""
    planes: dict[str, Faults] = request.node.stash.setdefault(_FAULTS, {})
    plane = planes.get(transport)
    if plane is None:
        from aiorobo.testing import Faults

        record = bool(request.config.getoption("--aiorobo-record-failures"))
        plane = planes[transport] = Faults(transport, clock=clock, record=record, **options)
    return plane


def _apply_fault_markers(item: pytest.Item, plane: Faults) -> None:
    for marker in reversed(list(item.iter_markers("aiorobo_faults"))):
        options = dict(marker.kwargs)
        scopes = [k for k in ("topic", "service", "node") if k in options]
        if len(scopes) != 1 or marker.args:
            raise pytest.UsageError(
                f"{item.nodeid}: aiorobo_faults takes exactly one of topic=, service=, node= "
                "and keyword effects (delay, jitter, loss, force, duplicate, reorder, bandwidth, "
                "seed)"
            )
        scope = scopes[0]
        getattr(plane, scope)(options.pop(scope), **options)


def _bag_name(item: pytest.Item) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", item.nodeid).strip("_") or "test"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Iterator[None]:
    """A failing test's report shows the faults in force; the flight recorder writes its
    bag."""
    outcome = yield
    report = outcome.get_result()  # type: ignore[attr-defined]
    planes = item.stash.get(_FAULTS, {})
    if report.when != "call" or not report.failed or not planes:
        return
    directory = item.config.getoption("--aiorobo-record-failures")
    for transport, plane in planes.items():
        if plane.rules or plane.history:
            report.sections.append((f"aiorobo faults ({transport})", plane.report()))
        if directory and plane.recorder is not None:
            name = _bag_name(item) + ("" if len(planes) == 1 else f"-{transport}")
            path = plane.recorder.write(os.path.join(directory, name))
            report.sections.append(("aiorobo flight recorder", f"wrote {path}"))


@pytest.fixture
def robo_context(request: pytest.FixtureRequest, robo_transport: str) -> Iterator[Context]:
    """A fresh, isolated context for one test, closed at its end (with any node left)."""
    ctx = _context_for(request, robo_transport)
    _register(request.node, ctx)
    yield ctx
    _finish(ctx)


@pytest.fixture
def make_node(robo_context: Context) -> Callable[..., Node]:
    """``make_node(name, namespace="", **options)``: a Node bound to ``robo_context``."""

    from aiorobo._node import Node

    def factory(name: str, namespace: str = "", **options: Any) -> Node:
        options.setdefault("context", robo_context)
        return Node(name, namespace, **options)

    return factory


@pytest.fixture
def node_factory(make_node: Callable[..., Node]) -> Callable[..., Node]:
    """An alias of ``make_node``."""
    return make_node


# -- Zenoh ---------------------------------------------------------------------------------------


def __getattr__(name: str) -> Any:
    """The old names of the router helpers, now in :mod:`aiorobo.testing.zenoh_router` and
    :mod:`aiorobo.testing.processes` (imported on use: loading the plugin stays light)."""
    if name == "free_tcp_port":
        from aiorobo.testing.processes import free_port

        return free_port
    if name == "ROUTER_START_TIMEOUT":
        from aiorobo.testing.zenoh_router import ROUTER_START_TIMEOUT

        return ROUTER_START_TIMEOUT
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@pytest.fixture(scope="session")
def zenoh_router() -> Iterator[str]:
    """A Zenoh router listening on ``tcp/127.0.0.1:<free port>`` (multicast scouting off), for
    the whole session; yields its endpoint and stops it at the end
    (:func:`aiorobo.testing.zenoh_router.router_process`)."""
    reason = zenoh_available()
    if reason is not None:
        pytest.skip(reason)
    from aiorobo.testing.zenoh_router import router_process

    with router_process() as endpoint:
        yield endpoint


@pytest.fixture
def zenoh_context(request: pytest.FixtureRequest, zenoh_router: str) -> Iterator[Context]:
    """A fresh context on the Zenoh transport, connected to ``zenoh_router``."""
    ctx = _context_for(request, "zenoh")
    _register(request.node, ctx)
    yield ctx
    _finish(ctx)
