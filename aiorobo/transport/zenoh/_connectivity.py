"""Whether a Zenoh session reaches anyone: the endpoints it tries, the no-router warning.

A session whose router is not running opens anyway (rmw_zenoh retries for ever), and then sees
only its own process. :class:`LonelinessWatch` says so once, on the console (a warning of the
``aiorobo.transport.zenoh`` logger), if no router and no peer answered within
:data:`WARN_AFTER` seconds. ``require_router`` instead makes opening the session fail when no
router answers within its timeout (:func:`require_router_options`).
"""

from __future__ import annotations

import json
import logging
import threading
from typing import Any

__all__ = [
    "WARN_AFTER",
    "LonelinessWatch",
    "connect_endpoints",
    "is_connected",
    "no_router_message",
    "require_router_options",
]

_log = logging.getLogger("aiorobo.transport.zenoh")

#: seconds after which a session that reaches nobody says so
WARN_AFTER = 3.0


def connect_endpoints(config: Any) -> list[str]:
    """The endpoints a session configuration connects to (after files and overrides)."""
    try:
        value = json.loads(config.get_json("connect/endpoints"))
    except Exception:  # pragma: no cover - a config always has the key
        return []
    if isinstance(value, dict):  # per-mode form: {"peer": [...], "router": [...]}
        value = value.get("peer", [])
    return [str(e) for e in value or []]


def no_router_message(endpoints: list[str]) -> str:
    """What the console says when nothing answered at ``endpoints``."""
    where = ", ".join(endpoints) or "no endpoint (connect/endpoints is empty)"
    return (
        f"no Zenoh router at {where}: this process sees only itself; "
        "start one with `aiorobo router`"
    )


def require_router_options(timeout_ms: int) -> dict[str, Any]:
    """Configuration that makes opening a peer session fail when no router answers within
    ``timeout_ms``."""
    return {
        "connect/timeout_ms": {"router": -1, "peer": int(timeout_ms), "client": int(timeout_ms)},
        "connect/exit_on_failure": {"router": False, "peer": True, "client": True},
    }


def is_connected(session: Any) -> bool:
    """True while the session has a router or another peer."""
    try:
        info = session.info
        return bool(info.routers_zid() or info.peers_zid())
    except Exception:  # closed
        return False


class LonelinessWatch:
    """Warn once if ``session`` reaches no router and no peer within ``after`` seconds."""

    def __init__(self, session: Any, endpoints: list[str], after: float = WARN_AFTER) -> None:
        self._session = session
        self._endpoints = endpoints
        self.warned = False
        self._timer = threading.Timer(after, self._check)
        self._timer.daemon = True
        self._timer.start()

    def _check(self) -> None:
        if not is_connected(self._session):
            self.warned = True
            _log.warning(no_router_message(self._endpoints))

    def cancel(self) -> None:
        """Stop watching (the session closes)."""
        self._timer.cancel()
