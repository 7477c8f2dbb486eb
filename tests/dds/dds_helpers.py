"""DDS test helpers: the loopback-only configuration, the participant guard, the private
network namespace, and free domain ids.

Every DDS participant a test creates must use :func:`loopback_config` (unicast on ``lo``,
multicast off, the one peer 127.0.0.1); :func:`guard_participants` makes any other fail the
test. Where the machine allows it (root), :func:`isolate_network` moves the test process into a
private network namespace holding only ``lo`` (brought up), so that a mistake cannot leave the
machine; processes the tests start inherit it.
"""

from __future__ import annotations

import ctypes
import fcntl
import os
import random
import socket
import struct
from typing import Any

import pytest

CLONE_NEWNET = 0x40000000
_SIOCGIFFLAGS = 0x8913
_SIOCSIFFLAGS = 0x8914
_IFF_UP = 0x1
_state: dict[str, Any] = {}


def _lo_up() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        ifreq = struct.pack("16sH14s", b"lo", 0, b"")
        flags = struct.unpack("16sH14s", fcntl.ioctl(s, _SIOCGIFFLAGS, ifreq))[1]
        fcntl.ioctl(s, _SIOCSIFFLAGS, struct.pack("16sH14s", b"lo", flags | _IFF_UP, b""))


def _interfaces() -> list[str]:
    return [name for _, name in socket.if_nameindex()]


def isolate_network() -> str:
    """Enter a private network namespace with only ``lo`` up, once per process.

    Returns how the tests are isolated; does nothing where the machine does not allow it
    (then the loopback configuration is the only guard). Call it before anything opens a
    socket: it moves the calling thread (and every thread and process it starts later), so
    a router started earlier would be out of reach.
    """
    if "how" in _state:
        return str(_state["how"])
    how = "loopback configuration only (no private network namespace)"
    if _interfaces() == ["lo"]:
        how = "already in a network namespace holding only lo"
        _lo_up()
    elif os.geteuid() == 0 and os.environ.get("AIOROBO_DDS_NO_NETNS") != "1":
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.unshare(CLONE_NEWNET) == 0:
            _lo_up()
            how = "private network namespace holding only lo"
    _state["how"] = how
    return how


def loopback_config(lease: float | None = None) -> str:
    """The loopback-only Cyclone configuration of every test participant."""
    from aiorobo.transport.dds import loopback_config as config

    return config(lease)


def session_domain() -> int:
    """A domain id for this test session (random, so that parallel sessions do not meet)."""
    if "domain" not in _state:
        _state["domain"] = random.Random(os.getpid()).randrange(1, 200)
    return int(_state["domain"])


def guard_participants(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Fail any participant created without the loopback-only configuration; returns the
    configurations seen."""
    from aiorobo.transport.dds import _participant
    from aiorobo.transport.dds._config import is_loopback_only

    seen: list[str] = []
    original = _participant.open_participant

    def checked(domain_id: int, config: str, enclave: str) -> Any:
        if not is_loopback_only(config):
            pytest.fail(f"a DDS participant without the loopback-only configuration: {config!r}")
        seen.append(config)
        return original(domain_id, config, enclave)

    monkeypatch.setattr(_participant, "open_participant", checked)
    return seen


def dds_options(lease: float | None = None) -> dict[str, Any]:
    """Context options for a test participant: loopback only, the session's domain."""
    return {
        "config": loopback_config(lease),
        "domain_id": session_domain(),
        "discovery_range": "SYSTEM_DEFAULT",
    }
