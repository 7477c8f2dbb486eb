"""Session and router configuration, as rmw_zenoh builds it.

The defaults follow rmw_zenoh's session file: peer mode, connect to a router on
``tcp/127.0.0.1:7447`` (retried for ever), listen on ``tcp/127.0.0.1:0``, multicast scouting
off, gossip to the router, timestamping on, shared memory off. ``ZENOH_SESSION_CONFIG_URI``
(``ZENOH_ROUTER_CONFIG_URI`` for the router) replaces the defaults with a file;
``ZENOH_CONFIG_OVERRIDE`` (``key/path=json5;...``) is applied after it, and explicit options
after that.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from typing import Any

import zenoh

from aiorobo._errors import TransportError

__all__ = [
    "DEFAULT_LEASE_MS",
    "DEFAULT_ROUTER_ENDPOINT",
    "DEFAULT_SHM_POOL",
    "parse_override",
    "router_config",
    "session_config",
    "shm_options",
]

DEFAULT_ROUTER_ENDPOINT = "tcp/127.0.0.1:7447"
#: the session lease (rmw_zenoh's 60 s): a hung peer is declared dead after this long
DEFAULT_LEASE_MS = 60_000

_COMMON: dict[str, Any] = {
    "scouting/multicast/enabled": False,
    "scouting/gossip/enabled": True,
    "scouting/gossip/multihop": False,
    "scouting/gossip/target": {"router": ["router", "peer"], "peer": ["router"]},
    "scouting/gossip/autoconnect": {"router": [], "peer": ["router", "peer"]},
    "timestamping/enabled": {"router": True, "peer": True, "client": True},
    "queries_default_timeout": 600_000,
    "transport/unicast/qos/enabled": True,
    "transport/link/tx/lease": DEFAULT_LEASE_MS,
    "transport/link/tx/keep_alive": 2,
    "transport/shared_memory/enabled": False,
    "adminspace/permissions/read": True,
    "adminspace/permissions/write": False,
}

_SESSION: dict[str, Any] = {
    "mode": "peer",
    "connect/endpoints": [DEFAULT_ROUTER_ENDPOINT],
    "connect/timeout_ms": {"router": -1, "peer": 0, "client": 0},
    "connect/exit_on_failure": {"router": False, "peer": False, "client": True},
    "connect/retry": {"period_init_ms": 1000, "period_max_ms": 4000, "period_increase_factor": 2},
    "listen/endpoints": ["tcp/127.0.0.1:0"],
    "open/return_conditions": {"connect_scouted": True, "declares": True},
}

_ROUTER: dict[str, Any] = {
    "mode": "router",
    "connect/endpoints": [],
    "listen/endpoints": [DEFAULT_ROUTER_ENDPOINT],
    "routing/router/peers_failover_brokering": False,
    "connect/timeout_ms": {"router": -1, "peer": -1, "client": 0},
    "connect/exit_on_failure": {"router": False, "peer": False, "client": True},
    "connect/retry": {"period_init_ms": 250, "period_max_ms": 1000, "period_increase_factor": 2},
    "scouting/delay": 0,  # multicast is off: nothing to wait for, start at once
    # forwards shared-memory samples between peers that use it (shared_memory=True); peers
    # that do not still get plain samples
    "transport/shared_memory/enabled": True,
    "transport/shared_memory/transport_optimization/enabled": False,
}


#: the shared memory pool of a session with ``shared_memory=True`` (ZENOH_SHM_ALLOC_SIZE)
DEFAULT_SHM_POOL = 64 * 1024 * 1024
#: samples from this size on go through shared memory (ZENOH_SHM_MESSAGE_SIZE_THRESHOLD)
DEFAULT_SHM_THRESHOLD = 3072


def _env_int(env: Mapping[str, str], name: str, default: int) -> int:
    text = env.get(name, "").strip()
    if not text:
        return default
    try:
        value = int(text)
    except ValueError:
        raise TransportError(f"{name} must be a number of bytes, not {text!r}") from None
    return value if value > 0 else default


def shm_options(env: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Settings that turn Zenoh's shared memory on, as rmw_zenoh's ``transport/shared_memory``
    section does: samples of at least ``ZENOH_SHM_MESSAGE_SIZE_THRESHOLD`` bytes (3072) travel
    through a pool of ``ZENOH_SHM_ALLOC_SIZE`` bytes (64 MiB) to peers on the same machine."""
    env = os.environ if env is None else env
    prefix = "transport/shared_memory"
    return {
        f"{prefix}/enabled": True,
        f"{prefix}/transport_optimization/enabled": True,
        f"{prefix}/transport_optimization/pool_size": _env_int(
            env, "ZENOH_SHM_ALLOC_SIZE", DEFAULT_SHM_POOL
        ),
        f"{prefix}/transport_optimization/message_size_threshold": _env_int(
            env, "ZENOH_SHM_MESSAGE_SIZE_THRESHOLD", DEFAULT_SHM_THRESHOLD
        ),
    }


def parse_override(text: str) -> list[tuple[str, str]]:
    """``key/path=json5;other/key=json5`` -> ``[(key, json5), ...]`` (ZENOH_CONFIG_OVERRIDE)."""
    pairs: list[tuple[str, str]] = []
    for item in text.split(";"):
        item = item.strip()
        if not item:
            continue
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise TransportError(
                f"ZENOH_CONFIG_OVERRIDE entries look like key/path=json5, not {item!r}"
            )
        pairs.append((key.strip(), value.strip()))
    return pairs


def _insert(config: zenoh.Config, key: str, value: str) -> None:
    try:
        config.insert_json5(key, value)
    except Exception as exc:  # zenoh raises ZError for a bad key or value
        raise TransportError(f"invalid Zenoh configuration {key}={value}: {exc}") from exc


def _build(
    defaults: Mapping[str, Any],
    file_env: str,
    config_file: str | None,
    options: Mapping[str, Any],
    env: Mapping[str, str],
) -> zenoh.Config:
    path = config_file or env.get(file_env)
    if path:
        try:
            config = zenoh.Config.from_file(path)
        except Exception as exc:
            raise TransportError(f"cannot load the Zenoh configuration {path}: {exc}") from exc
    else:
        config = zenoh.Config()
        for key, value in {**_COMMON, **defaults}.items():
            _insert(config, key, json.dumps(value))
    for key, text in parse_override(env.get("ZENOH_CONFIG_OVERRIDE", "")):
        _insert(config, key, text)
    for key, value in options.items():
        _insert(config, key, json.dumps(value))
    return config


def session_config(
    *,
    connect: Sequence[str] | None = None,
    listen: Sequence[str] | None = None,
    lease_ms: int | None = None,
    config_file: str | None = None,
    extra: Mapping[str, Any] | None = None,
    env: Mapping[str, str] | None = None,
) -> zenoh.Config:
    """A peer session's configuration (rmw_zenoh's defaults, file, override, then options)."""
    options: dict[str, Any] = dict(extra or {})
    if connect is not None:
        options["connect/endpoints"] = list(connect)
    if listen is not None:
        options["listen/endpoints"] = list(listen)
    if lease_ms is not None:
        options["transport/link/tx/lease"] = int(lease_ms)
    return _build(
        _SESSION,
        "ZENOH_SESSION_CONFIG_URI",
        config_file,
        options,
        os.environ if env is None else env,
    )


def router_config(
    *,
    listen: Sequence[str] | None = None,
    connect: Sequence[str] | None = None,
    config_file: str | None = None,
    extra: Mapping[str, Any] | None = None,
    env: Mapping[str, str] | None = None,
) -> zenoh.Config:
    """A router's configuration (like rmw_zenohd's, but listening on 127.0.0.1 by default).

    ``connect``: other routers to mesh with (retried for ever, so that a router that restarts
    is joined again)."""
    options: dict[str, Any] = dict(extra or {})
    if listen is not None:
        options["listen/endpoints"] = list(listen)
    if connect:
        options["connect/endpoints"] = list(connect)
    return _build(
        _ROUTER,
        "ZENOH_ROUTER_CONFIG_URI",
        config_file,
        options,
        os.environ if env is None else env,
    )
