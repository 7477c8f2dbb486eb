"""The DDS transport (ROS 2's DDS mapping, as rmw_cyclonedds_cpp speaks it); the only package
that imports the Cyclone DDS binding.

``Context(transport="dds")`` loads :class:`DdsTransport`. :func:`loopback_config` is the
configuration that keeps a participant on loopback unicast (tests, examples, benchmarks).
"""

from __future__ import annotations

from aiorobo.transport.dds._config import loopback_config as loopback_config
from aiorobo.transport.dds._transport import DdsTransport as DdsTransport

__all__ = ["DdsTransport", "loopback_config"]
