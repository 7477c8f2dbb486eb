"""The old home of the transport interface, kept so that old imports keep working.

The contract now lives in :mod:`aiorobo.transport` and the events in :mod:`aiorobo.events`;
import from there.
"""

from __future__ import annotations

from aiorobo.events import (
    DeadlineMissed,
    EndpointEvent,
    IncompatibleQoS,
    IncompatibleType,
    LivelinessChanged,
    LivelinessLost,
    Matched,
    MessageInfo,
    RemoteLiveliness,
)
from aiorobo.transport import (
    ClientLink,
    Codec,
    EndpointSpec,
    IncomingRequest,
    Origin,
    PublisherLink,
    RequestContext,
    RequestHandler,
    Sample,
    ServiceLink,
    Sink,
    SubscriptionLink,
    Transport,
    new_gid,
)

__all__ = [
    "ClientLink",
    "Codec",
    "DeadlineMissed",
    "EndpointEvent",
    "EndpointSpec",
    "IncomingRequest",
    "IncompatibleQoS",
    "IncompatibleType",
    "LivelinessChanged",
    "LivelinessLost",
    "Matched",
    "MessageInfo",
    "Origin",
    "PublisherLink",
    "RemoteLiveliness",
    "RequestContext",
    "RequestHandler",
    "Sample",
    "ServiceLink",
    "Sink",
    "SubscriptionLink",
    "Transport",
    "new_gid",
]
