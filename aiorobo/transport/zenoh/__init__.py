"""The Zenoh transport (rmw_zenoh's wire format); the only package that imports zenoh.

``Context(transport="zenoh")`` loads :class:`ZenohTransport`; ``aiorobo router`` (or
``python -m aiorobo.transport.zenoh.router``) runs a Zenoh router like rmw_zenohd.
"""

from __future__ import annotations

from aiorobo.transport.zenoh._transport import ZenohTransport as ZenohTransport

__all__ = ["ZenohTransport"]
