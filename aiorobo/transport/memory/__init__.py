"""The in-process transport (the default): nodes of one process, matched directly.

Sealed message objects travel by reference (zero copy); ``Context(transport="memory+cdr")``
round-trips every payload through the codec so that codec paths are exercised without a
network. Matching follows rmw_zenoh's rules, so that a test behaves the same on memory and on
Zenoh.

- :mod:`._transport`: :class:`MemoryTransport` (nodes, the graph, matching);
- :mod:`._topics`: publishers and subscriptions (the zero-copy fan-out);
- :mod:`._services`: servers and clients (requests and replies by reference).
"""

from __future__ import annotations

from aiorobo.transport.memory._transport import MemoryTransport as MemoryTransport

__all__ = ["MemoryTransport"]
