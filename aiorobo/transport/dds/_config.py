"""Cyclone DDS configuration from aiorobo's options and ROS 2's environment (pure).

Discovery follows Jazzy's variables, as rmw_cyclonedds_cpp applies them:

- ``ROS_DOMAIN_ID``: the domain;
- ``ROS_AUTOMATIC_DISCOVERY_RANGE``: ``LOCALHOST`` (aiorobo's default: unicast on 127.0.0.1,
  multicast off), ``SUBNET`` (ROS 2's default: multicast discovery on the LAN), ``OFF`` (no
  discovery at all) or ``SYSTEM_DEFAULT`` (Cyclone's own defaults, or ``CYCLONEDDS_URI``);
- ``ROS_STATIC_PEERS``: ``;``-separated addresses added as unicast peers (LOCALHOST, SUBNET);
- ``CYCLONEDDS_URI``: the user's Cyclone configuration, applied after aiorobo's fragment (so
  it wins where both set something).

:func:`loopback_config` is the configuration of tests, examples and benchmarks.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from xml.sax.saxutils import quoteattr

from aiorobo._errors import TransportError

__all__ = [
    "DEFAULT_RANGE",
    "DISCOVERY_RANGES",
    "discovery_range",
    "domain_config",
    "is_loopback_only",
    "loopback_config",
    "static_peers",
]

#: the values ``ROS_AUTOMATIC_DISCOVERY_RANGE`` takes
DISCOVERY_RANGES = ("LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT")
#: aiorobo's default discovery range (ROS 2's is SUBNET)
DEFAULT_RANGE = "LOCALHOST"
_MAX_PARTICIPANTS = 32


def discovery_range(value: str | None = None, env: Mapping[str, str] | None = None) -> str:
    """The discovery range: ``value``, else ``ROS_AUTOMATIC_DISCOVERY_RANGE``, else LOCALHOST."""
    env = os.environ if env is None else env
    chosen = value if value is not None else env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "")
    chosen = chosen.strip().upper() or DEFAULT_RANGE
    if chosen not in DISCOVERY_RANGES:
        raise TransportError(
            f"unknown discovery range {chosen!r}: use one of {', '.join(DISCOVERY_RANGES)} "
            "(ROS_AUTOMATIC_DISCOVERY_RANGE)"
        )
    return chosen


def static_peers(
    value: Sequence[str] | None = None, env: Mapping[str, str] | None = None
) -> tuple[str, ...]:
    """Static peers: ``value``, else the ``;``-separated ``ROS_STATIC_PEERS``."""
    env = os.environ if env is None else env
    peers = list(value) if value is not None else env.get("ROS_STATIC_PEERS", "").split(";")
    cleaned = tuple(p.strip() for p in peers if p.strip())
    for peer in cleaned:
        if not re.fullmatch(r"[A-Za-z0-9.:\[\]_-]+", peer):
            raise TransportError(f"not a peer address: {peer!r} (ROS_STATIC_PEERS)")
    return cleaned


def _duration(seconds: float) -> str:
    if seconds <= 0:
        raise TransportError(f"a lease must be a positive number of seconds, not {seconds!r}")
    return f"{round(seconds * 1000)} ms"


def _peers(addresses: Sequence[str]) -> str:
    if not addresses:
        return ""
    return "<Peers>" + "".join(f"<Peer address={quoteattr(a)}/>" for a in addresses) + "</Peers>"


def domain_config(
    *,
    range_: str,
    peers: Sequence[str] = (),
    lease: float | None = None,
    user_config: str | None = None,
) -> str:
    """The configuration string for the domain (a fragment, then the user's, comma-separated)."""
    general = discovery = ""
    if range_ == "LOCALHOST":
        # the loopback interface, unless the user's configuration picks interfaces (Cyclone
        # refuses an interface selected twice)
        general = "<AllowMulticast>false</AllowMulticast>"
        if not user_config:
            general = (
                '<Interfaces><NetworkInterface address="127.0.0.1" multicast="false"/>'
                "</Interfaces>" + general
            )
        discovery = (
            "<ParticipantIndex>auto</ParticipantIndex>"
            f"<MaxAutoParticipantIndex>{_MAX_PARTICIPANTS}</MaxAutoParticipantIndex>"
            + _peers(["127.0.0.1", *peers])
        )
    elif range_ == "SUBNET":
        discovery = _peers(peers)
    elif range_ == "OFF":
        general = "<AllowMulticast>false</AllowMulticast>"
        discovery = (
            f"<ParticipantIndex>none</ParticipantIndex><Tag>ros_discovery_off_{os.getpid()}</Tag>"
        )
    if lease is not None:
        discovery += f"<LeaseDuration>{_duration(lease)}</LeaseDuration>"
    parts = []
    if general or discovery:
        body = (f"<General>{general}</General>" if general else "") + (
            f"<Discovery>{discovery}</Discovery>" if discovery else ""
        )
        parts.append(f'<CycloneDDS><Domain Id="any">{body}</Domain></CycloneDDS>')
    if user_config:
        parts.append(user_config)
    return ",".join(parts)


def loopback_config(lease: float | None = None) -> str:
    """Unicast on the loopback interface only, multicast off, the one peer 127.0.0.1.

    What every test, example and benchmark participant uses (``config=loopback_config()``).
    """
    lease_xml = f"<LeaseDuration>{_duration(lease)}</LeaseDuration>" if lease is not None else ""
    return (
        '<CycloneDDS><Domain Id="any"><General><Interfaces>'
        '<NetworkInterface name="lo" multicast="false"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast><DontRoute>true</DontRoute></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{_MAX_PARTICIPANTS}</MaxAutoParticipantIndex>"
        f'<Peers><Peer address="127.0.0.1"/></Peers>{lease_xml}</Discovery>'
        "</Domain></CycloneDDS>"
    )


def is_loopback_only(config: str) -> bool:
    """True when ``config`` keeps a participant on loopback unicast (what tests require)."""
    compact = re.sub(r"\s+", "", config)
    peers = re.findall(r'<Peeraddress="([^"]*)"', compact)
    return (
        "<AllowMulticast>false</AllowMulticast>" in compact
        and ('<NetworkInterfacename="lo"' in compact or 'address="127.0.0.1"multicast' in compact)
        and bool(peers)
        and all(p in ("127.0.0.1", "localhost") for p in peers)
        and "file://" not in compact
    )
