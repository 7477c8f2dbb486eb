"""The Zenoh transport: nodes of several processes and machines, in rmw_zenoh's wire format.

One Zenoh session per context, opened in a worker thread. The graph comes from rmw_zenoh's
liveliness tokens (``@ros2_lv/<domain>/**``): as rmw_zenoh does, the session first queries the
tokens alive (a liveliness GET), then keeps a liveliness subscriber; both feed the
transport's :class:`GraphCache` on the loop's thread, and local endpoints match against it
(:mod:`aiorobo.transport._matching`, rmw_zenoh's rule: every QoS matches). See
``research/rmw_zenoh.md`` for every wire fact.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import itertools
import logging
import time
from collections.abc import Sequence
from typing import Any

import anyio
import zenoh

from aiorobo._errors import ClosedError, TransportError
from aiorobo.events import EndpointInfo, NodeInfo
from aiorobo.transport import (
    ClientLink,
    EndpointSpec,
    LocalEndpoint,
    Matcher,
    PublisherLink,
    RequestHandler,
    ServiceLink,
    Sink,
    SubscriptionLink,
    Transport,
)
from aiorobo.transport.zenoh._bridge import LoopCaller
from aiorobo.transport.zenoh._config import session_config, shm_options
from aiorobo.transport.zenoh._connectivity import (
    LonelinessWatch,
    connect_endpoints,
    is_connected,
    no_router_message,
    require_router_options,
)
from aiorobo.transport.zenoh._keys import data_key, dds_type_name, ros_type_name, strip_name
from aiorobo.transport.zenoh._sender import PutSender
from aiorobo.transport.zenoh._tokens import (
    LIVELINESS_PREFIX,
    TokenInfo,
    entity_token,
    gid_of,
    node_token,
    parse_token,
)

__all__ = ["UNSET_HASH", "ZenohTransport"]

_log = logging.getLogger("aiorobo.transport.zenoh")
#: what rosidl writes for a type without a hash
UNSET_HASH = "RIHS00_" + "0" * 64
#: how long (s) closing the session waits for publishers' queues to be put
FLUSH_TIMEOUT = 5.0
#: the type chunk of a raw subscription that takes any type
ANY_TYPE = "aiorobo::msg::dds_::Any_"
#: how long (s) the initial liveliness query waits for replies
_QUERY_TIMEOUT_S = 5.0


def _registered_hash(type_name: str) -> str:
    """The RIHS01 hash of a known interface by name ('' if unknown)."""
    from aiorobo._registry import get_interface

    try:
        return str(getattr(get_interface(type_name), "__ros_hash__", ""))
    except Exception:
        return ""


class ZenohTransport(Transport):
    """Nodes anywhere a Zenoh network reaches (``Context(transport="zenoh")``).

    Options: ``connect`` / ``listen`` (endpoint lists, default ``tcp/127.0.0.1:7447`` and
    ``tcp/127.0.0.1:0``), ``lease_ms`` (how soon a hung peer is declared gone; rmw_zenoh's
    60000 by default), ``config_file`` (else ``ZENOH_SESSION_CONFIG_URI``), ``config`` (more
    ``{key/path: value}`` settings), ``keep_all_wait`` (seconds a full KEEP_ALL subscription
    holds Zenoh, and so its publishers, back before it drops what comes, 1.0), ``busy_poll``
    (seconds a subscription's loop keeps polling for the next sample after one arrived, 0:
    lower latency for request/reply traffic, a busy core while it polls),
    ``require_router`` (fail to start, with a :class:`~aiorobo.TransportError` naming the
    endpoints tried, when no router answers within ``router_timeout`` seconds; otherwise a
    session that reaches nobody within a few seconds says so once on the console),
    ``shared_memory`` (Zenoh's shared memory for large samples between processes of one
    machine, rmw_zenoh's ``transport/shared_memory/enabled``; both ends need it).
    ``ZENOH_CONFIG_OVERRIDE`` applies.
    """

    name = "zenoh"
    serializes = True

    def __init__(
        self,
        domain_id: int = 0,
        *,
        connect: Sequence[str] | None = None,
        listen: Sequence[str] | None = None,
        lease_ms: int | None = None,
        config_file: str | None = None,
        config: dict[str, Any] | None = None,
        keep_all_wait: float = 1.0,
        busy_poll: float = 0.0,
        enclave: str = "/",
        require_router: bool = False,
        router_timeout: float = 3.0,
        shared_memory: bool = False,
    ) -> None:
        super().__init__()
        self.domain_id = int(domain_id)
        self.keep_all_wait = keep_all_wait
        if not 0.0 <= busy_poll <= 1.0:
            raise TransportError(f"busy_poll must be 0 to 1 seconds, not {busy_poll!r}")
        self.busy_poll = float(busy_poll)
        self.enclave = enclave
        extra = dict(config or {})
        if shared_memory:
            extra = {**shm_options(), **extra}
        self.require_router = require_router
        if require_router:
            extra.update(require_router_options(round(router_timeout * 1000)))
        self._config = session_config(
            connect=connect,
            listen=listen,
            lease_ms=lease_ms,
            config_file=config_file,
            extra=extra,
        )
        #: the endpoints the session connects to (files and ZENOH_CONFIG_OVERRIDE applied)
        self.connect_endpoints = connect_endpoints(self._config)
        self._watch: LonelinessWatch | None = None
        self.graph.reaches_others = lambda: self.connected
        self._session: zenoh.Session | None = None
        self.zid = ""
        self._ids = itertools.count()
        self._nids: dict[tuple[str, str], int] = {}
        self._node_tokens: dict[object, Any] = {}
        self._tokens: dict[bytes, Any] = {}  # wire gid -> liveliness token (local endpoints)
        self._locals: dict[bytes, LocalEndpoint] = {}
        self._invalid_logged: set[str] = set()
        self.matcher = Matcher(self.rules)
        self._graph_sub: Any = None
        self.caller: LoopCaller
        self._senders: list[PutSender] = []

    # -- lifecycle ---------------------------------------------------------------------------

    @property
    def lonely_warned(self) -> bool:
        """True once the session said on the console that it reaches nobody."""
        return self._watch is not None and self._watch.warned

    @property
    def connected(self) -> bool:
        """True while the session reaches a router or another peer (False: it sees only
        this process)."""
        return self._session is not None and is_connected(self._session)

    @property
    def session(self) -> zenoh.Session:
        """The open Zenoh session."""
        if self._session is None:
            raise ClosedError("the Zenoh transport is not started (or already closed)")
        return self._session

    async def start(self) -> None:
        self.caller = LoopCaller(self.busy_poll)
        try:
            self._session = await anyio.to_thread.run_sync(zenoh.open, self._config)
        except Exception as exc:
            if self.require_router:
                raise TransportError(
                    f"{no_router_message(self.connect_endpoints)} ({exc})"
                ) from None
            raise TransportError(f"cannot open a Zenoh session: {exc}") from exc
        self.zid = str(self._session.zid())
        if not self.require_router:
            self._watch = LonelinessWatch(self._session, self.connect_endpoints)
        prefix = f"{LIVELINESS_PREFIX}/{self.domain_id}/**"
        caller = self.caller

        def on_token(sample: zenoh.Sample) -> None:
            key, alive = str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT
            caller.call_soon(lambda: self._on_token(key, alive))

        # rmw_zenoh's discovery: the tokens alive now (a liveliness query), then the changes
        # (a subscriber; its history repeats what the query found, which the graph ignores)
        self._graph_sub = self._session.liveliness().declare_subscriber(
            prefix, zenoh.handlers.Callback(on_token, indirect=False), history=True
        )
        await self._query_tokens(prefix)

    async def _query_tokens(self, prefix: str) -> None:
        """The liveliness GET at session start: the tokens alive now are in the graph before
        ``start()`` returns (bounded by :data:`_QUERY_TIMEOUT_S`)."""
        caller = self.caller
        done = anyio.Event()

        def on_reply(reply: zenoh.Reply) -> None:
            ok = reply.ok
            if ok is not None:
                caller.call_soon(functools.partial(self._on_token, str(ok.key_expr), True))

        def on_done() -> None:
            caller.call_soon(done.set)

        self.session.liveliness().get(
            prefix,
            zenoh.handlers.Callback(on_reply, on_done, indirect=False),
            timeout=_QUERY_TIMEOUT_S,
        )
        with anyio.move_on_after(_QUERY_TIMEOUT_S + 1.0):
            await done.wait()

    async def aclose(self) -> None:
        session, self._session = self._session, None
        if session is None:
            return
        if self._watch is not None:
            self._watch.cancel()
        await self._flush_senders()
        for local in list(self._locals.values()):
            self.withdraw(local)
        for token in self._node_tokens.values():
            _undeclare(token)
        self._node_tokens.clear()
        await anyio.to_thread.run_sync(session.close)

    def add_sender(self, sender: PutSender) -> PutSender:
        """Remember a KEEP_ALL publisher's sender, so that closing flushes it."""
        self._senders = [s for s in self._senders if not s.finished]
        self._senders.append(sender)
        return sender

    async def _flush_senders(self) -> None:
        """Let every publisher's thread put what it holds (at most :data:`FLUSH_TIMEOUT`)."""
        senders, self._senders = self._senders, []
        for sender in senders:
            sender.close()
        pending = [s for s in senders if not s.finished]
        if not pending:
            return

        def wait_all() -> None:
            deadline = time.monotonic() + FLUSH_TIMEOUT
            for sender in pending:
                if not sender.flush(max(0.0, deadline - time.monotonic())):
                    _log.warning(
                        "closing the Zenoh session with %d samples not sent", sender.queued
                    )

        await anyio.to_thread.run_sync(wait_all)

    # -- graph from liveliness ----------------------------------------------------------------

    def _on_token(self, key: str, alive: bool) -> None:
        try:
            info = parse_token(key)
        except ValueError as exc:
            if key not in self._invalid_logged:
                self._invalid_logged.add(key)
                _log.warning("ignoring an invalid liveliness token: %s", exc)
            return
        if info.zid == self.zid or info.domain_id != self.domain_id:
            return  # our own entities are in the graph already
        if info.kind is None:
            node = NodeInfo(info.node_name, info.namespace, info.enclave, local=False)
            if alive:
                self.graph.add_node(node, (info.zid, info.nid))
            else:
                self.graph.remove_node(node, (info.zid, info.nid))
            return
        endpoint = _endpoint_info(info, gid_of(key))
        if alive:
            if self.graph.endpoint(endpoint.gid) is None:
                self.graph.add_endpoint(endpoint)
                self.matcher.appeared(endpoint)
        elif self.graph.endpoint(endpoint.gid) is not None:
            self.graph.remove_endpoint(endpoint.gid)
            self.matcher.vanished(endpoint)

    # -- nodes -------------------------------------------------------------------------------

    def _nid(self, namespace: str, name: str) -> int:
        nid = self._nids.get((namespace, name))
        if nid is None:
            nid = self._nids[(namespace, name)] = next(self._ids)
        return nid

    def add_node(self, node: NodeInfo, key: object) -> None:
        nid = next(self._ids)
        self._nids[(node.namespace, node.name)] = nid
        token = node_token(self.domain_id, self.zid, nid, node.namespace, node.name, self.enclave)
        self._node_tokens[key] = self.session.liveliness().declare_token(token)
        self.graph.add_node(node, key)

    def remove_node(self, node: NodeInfo, key: object) -> None:
        token = self._node_tokens.pop(key, None)
        if token is not None:
            _undeclare(token)
        self.graph.remove_node(node, key)

    # -- entities ----------------------------------------------------------------------------

    def _type_of(self, spec: EndpointSpec) -> tuple[str, str]:
        """The (DDS type name, type hash) of an endpoint's key and token."""
        info = spec.info
        if not info.type_name:
            return "", ""
        type_hash = info.type_hash or _registered_hash(info.type_name) or UNSET_HASH
        return dds_type_name(info.type_name), type_hash

    def _declare(
        self, spec: EndpointSpec, dds_type: str, type_hash: str, cls: type[LocalEndpoint]
    ) -> LocalEndpoint:
        """Give the endpoint its token and wire GID; put it in the graph and match it."""
        info = spec.info
        eid = next(self._ids)
        nid = self._nid(info.node_namespace, info.node_name)
        token = entity_token(
            self.domain_id, self.zid, nid, eid, info.kind, info.node_namespace, info.node_name,
            info.name, dds_type or ANY_TYPE, type_hash or UNSET_HASH,
            info.qos, self.enclave,
        )  # fmt: skip
        wire = dataclasses.replace(info, gid=gid_of(token), type_hash=type_hash)
        local = cls(wire, spec.on_event)
        self._locals[wire.gid] = local
        self.graph.add_endpoint(wire)
        self.matcher.add_local(local, self.graph.endpoints(name=info.name))
        self._tokens[wire.gid] = token
        return local

    def _announce(self, local: LocalEndpoint) -> None:
        """Declare the liveliness token (after the Zenoh entity, as rmw_zenoh does)."""
        gid = local.info.gid
        self._tokens[gid] = self.session.liveliness().declare_token(self._tokens[gid])

    def withdraw(self, local: LocalEndpoint) -> bool:
        """Remove a local endpoint from the graph; False if it was withdrawn already."""
        gid = local.info.gid
        if self._locals.pop(gid, None) is None:
            return False
        token = self._tokens.pop(gid, None)
        if token is not None and not isinstance(token, str):
            _undeclare(token)
        self.graph.remove_endpoint(gid)
        self.matcher.remove_local(local)
        return True

    def local_endpoint(self, gid: bytes) -> LocalEndpoint | None:
        """This session's endpoint with wire GID ``gid``, if it is one."""
        return self._locals.get(gid)

    def sent_sequences(self) -> dict[bytes, int]:
        """The last sequence number each of this session's publishers has sent, by GID."""
        return {gid: local.sent_seq for gid, local in self._locals.items() if local.sent_seq}

    def undeclare(self, entity: Any) -> None:
        """Undeclare a Zenoh entity, ignoring a session closed meanwhile."""
        if self._session is not None:
            _undeclare(entity)

    def _key(self, name: str, dds_type: str, type_hash: str) -> str:
        return data_key(self.domain_id, name, dds_type, type_hash)

    def create_publisher(self, spec: EndpointSpec) -> PublisherLink:
        from aiorobo.transport.zenoh._topics import ZenohPublisher

        dds_type, type_hash = self._type_of(spec)
        local = self._declare(spec, dds_type, type_hash, LocalEndpoint)
        link = ZenohPublisher(self, local, self._key(spec.info.name, dds_type, type_hash), spec)
        self._announce(local)
        return link

    def create_subscription(self, spec: EndpointSpec, sink: Sink) -> SubscriptionLink:
        from aiorobo.transport.zenoh._topics import ZenohSubscription

        dds_type, type_hash = self._type_of(spec)
        local = self._declare(spec, dds_type, type_hash, LocalEndpoint)
        name = spec.info.name
        if not dds_type:  # a raw subscription of any type
            key = f"{self.domain_id}/{strip_name(name)}/*/*"
        elif spec.message is None and not spec.info.type_hash:  # raw, of a type by name only
            key = self._key(name, dds_type, "*")
        else:  # rmw_zenoh's exact key: another definition (hash) never reaches us
            key = self._key(name, dds_type, type_hash)
        link = ZenohSubscription(self, local, key, sink, spec.message)
        self._announce(local)
        return link

    def create_service(self, spec: EndpointSpec, handler: RequestHandler) -> ServiceLink:
        from aiorobo.transport.zenoh._services import ZenohServer

        dds_type, type_hash = self._type_of(spec)
        local = self._declare(spec, dds_type, type_hash, LocalEndpoint)
        key = self._key(spec.info.name, dds_type, type_hash)
        link = ZenohServer(self, local, key, handler, spec)
        self._announce(local)
        return link

    def create_client(self, spec: EndpointSpec) -> ClientLink:
        from aiorobo.transport.zenoh._services import ZenohClient

        dds_type, type_hash = self._type_of(spec)
        local = self._declare(spec, dds_type, type_hash, ZenohClient.endpoint_class)
        link = ZenohClient(self, local, self._key(spec.info.name, dds_type, type_hash), spec)
        self._announce(local)
        return link


def _endpoint_info(info: TokenInfo, gid: bytes) -> EndpointInfo:
    assert info.kind is not None and info.qos is not None
    return EndpointInfo(
        kind=info.kind,
        name=info.topic,
        type_name=""
        if info.dds_type == ANY_TYPE
        else ros_type_name(info.dds_type) or info.dds_type,
        type_hash=info.type_hash if info.type_hash.startswith("RIHS01_") else "",
        qos=info.qos,
        node_name=info.node_name,
        node_namespace=info.namespace,
        gid=gid,
    )


def _undeclare(entity: Any) -> None:
    with contextlib.suppress(Exception):  # the session closed first: nothing to withdraw
        entity.undeclare()
