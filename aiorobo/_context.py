"""The context: one transport and one clock shared by the nodes that run on it.

Nodes without an explicit context use the default one of their event loop (kept in an anyio
``RunVar``), configured from the environment and closed with its last node:

- ``AIOROBO_TRANSPORT``: ``memory`` (default), ``memory+cdr`` or ``zenoh``;
- ``ROS_DOMAIN_ID``: the domain (0 by default), used by network transports.
"""

from __future__ import annotations

import importlib
import logging
import os
from typing import Any, Protocol

import anyio
from anyio.lowlevel import RunVar

from aiorobo._errors import AioroboError, ClosedError, TransportError
from aiorobo.clock import Clock, SystemClock
from aiorobo.transport import Transport

__all__ = ["Context", "ContextMember", "default_context"]

_DEFAULT: RunVar[Context] = RunVar("aiorobo_default_context")

#: transport names -> (module, class name, keyword arguments)
_TRANSPORTS: dict[str, tuple[str, str, dict[str, Any]]] = {
    "memory": ("aiorobo.transport.memory", "MemoryTransport", {}),
    "memory+cdr": ("aiorobo.transport.memory", "MemoryTransport", {"cdr": True}),
    "zenoh": ("aiorobo.transport.zenoh", "ZenohTransport", {}),
    "dds": ("aiorobo.transport.dds", "DdsTransport", {}),
}


def _make_transport(spec: str | Transport, options: dict[str, Any]) -> Transport:
    if isinstance(spec, Transport):
        return spec
    entry = _TRANSPORTS.get(spec)
    if entry is None:
        known = ", ".join(sorted(_TRANSPORTS))
        raise TransportError(f"unknown transport {spec!r}; choose one of {known}")
    module_name, class_name, kwargs = entry
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise TransportError(
            f"the {spec} transport is not available ({exc}); "
            f"install it with `pip install 'aiorobo[{spec}]'`"
        ) from exc
    transport: Transport = getattr(module, class_name)(**kwargs, **options)
    return transport


class ContextMember(Protocol):
    """What a context needs of the nodes bound to it."""

    @property
    def fqn(self) -> str:
        """The node's fully qualified name."""
        ...

    @property
    def logger(self) -> logging.Logger:
        """The node's logger."""
        ...

    async def aclose(self) -> None:
        """Close the node."""
        ...


class Context:
    """A transport and a clock, shared by nodes.

    ``Context(transport="memory" | "memory+cdr" | "zenoh" | Transport, clock=None,
    domain_id=None, **transport_options)``. Use it as ``async with Context(...) as ctx`` and
    pass ``context=ctx`` to nodes, or let nodes use the default context of their event loop.
    """

    def __init__(
        self,
        transport: str | Transport | None = None,
        *,
        clock: Clock | None = None,
        domain_id: int | None = None,
        **transport_options: Any,
    ) -> None:
        name = transport if transport is not None else os.environ.get("AIOROBO_TRANSPORT", "memory")
        if domain_id is None:
            raw = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
            try:
                domain_id = int(raw)
            except ValueError:
                raise TransportError(f"ROS_DOMAIN_ID must be an integer, not {raw!r}") from None
        self.domain_id = domain_id
        if isinstance(name, str) and name in ("zenoh", "dds"):
            transport_options.setdefault("domain_id", domain_id)
        self.transport: Transport = _make_transport(name, transport_options)
        self.clock: Clock = clock if clock is not None else SystemClock()
        self.nodes: list[ContextMember] = []
        self._started = False
        self._closed = False
        self._is_default = False
        self._lock = anyio.Lock()

    @property
    def closed(self) -> bool:
        """True once closed."""
        return self._closed

    async def start(self) -> Context:
        """Start the transport (done by the first node that binds, if not before)."""
        async with self._lock:
            if self._closed:
                raise ClosedError("this context is closed; create a new Context")
            if not self._started:
                await self.transport.start()
                self._started = True
        return self

    async def aclose(self) -> None:
        """Close every node still bound, then the transport."""
        if self._closed:
            return
        for node in list(self.nodes):
            await node.aclose()
        self._closed = True
        if self._started:
            await self.transport.aclose()
        if self._is_default and _DEFAULT.get(None) is self:
            _DEFAULT.set(None)  # type: ignore[arg-type]

    async def __aenter__(self) -> Context:
        return await self.start()

    async def __aexit__(self, *exc_info: object) -> None:
        await self.aclose()

    async def attach(self, node: ContextMember) -> None:
        """Bind a starting node (done by the node): start the context if needed, and close
        an older node of the same name."""
        await self.start()
        # the newcomer joins before the node it replaces leaves, so that replacing the last
        # node of a default context (a re-run notebook cell) keeps the context open
        replaced = [other for other in self.nodes if other.fqn == node.fqn and other is not node]
        self.nodes.append(node)
        for other in replaced:
            node.logger.warning(
                "a node named %s already runs in this context: closing the old one", node.fqn
            )
            await other.aclose()

    async def detach(self, node: ContextMember) -> None:
        """Unbind a closed node (done by the node); the default context closes with its last
        node."""
        if node in self.nodes:
            self.nodes.remove(node)
        if self._is_default and not self.nodes:
            await self.aclose()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "started" if self._started else "new"
        return f"<Context {self.transport.name} {state}, {len(self.nodes)} nodes>"


def default_context() -> Context:
    """The default context of the running event loop (created on first use)."""
    try:
        ctx = _DEFAULT.get(None)
    except RuntimeError as exc:  # no event loop
        raise AioroboError("the default context needs a running event loop") from exc
    if ctx is None or ctx.closed:
        ctx = Context()
        ctx._is_default = True
        _DEFAULT.set(ctx)
    return ctx
