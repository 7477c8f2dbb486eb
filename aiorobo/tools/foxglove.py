"""Live view: every topic of the graph on the Foxglove WebSocket protocol.

foxglove-sdk's server accepts only the subprotocol ``foxglove.sdk.v1``, while Lichtblick and
older Foxglove clients offer ``foxglove.websocket.v1`` (the same protocol under its older
name), so the bridge serves the documented protocol itself on ``websockets`` and accepts
both names, echoing the one the client offered. Channels carry ``cdr`` messages with
``ros2msg`` schemas (the concatenated .msg text); the CDR bytes pass through untouched.
Topics appearing later are advertised live, and each topic is subscribed to only while some
client subscribes to it. Bound to 127.0.0.1 unless told otherwise. asyncio only
(``websockets`` is asyncio-based).
"""

from __future__ import annotations

import asyncio
import json
import struct
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import anyio
import anyio.abc

from aiorobo import AioroboError, ClosedError
from aiorobo.graph import EndpointKind, GraphEventKind

if TYPE_CHECKING:
    from websockets.asyncio.server import Server, ServerConnection

    from aiorobo import GenericSubscription, Node

__all__ = ["SUBPROTOCOLS", "FoxgloveBridge", "serve_foxglove"]

#: accepted WebSocket subprotocols (current SDK name first, then the older one)
SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
_MESSAGE_DATA = 0x01
_FRAME_HEAD = struct.Struct("<BIQ")
_CLIENT_QUEUE = 1000


@dataclass(slots=True)
class _Channel:
    id: int
    topic: str
    type_name: str
    definition: str

    def advertisement(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "topic": self.topic,
            "encoding": "cdr",
            "schemaName": self.type_name,
            "schema": self.definition,
            "schemaEncoding": "ros2msg",
        }


@dataclass(slots=True, eq=False)
class _Client:
    connection: ServerConnection
    subscriptions: dict[int, int] = field(default_factory=dict)  #: subscription id -> channel
    queue: asyncio.Queue[bytes | str] = field(default_factory=lambda: asyncio.Queue(_CLIENT_QUEUE))
    dropped: int = 0

    def send(self, frame: bytes | str) -> None:
        try:
            self.queue.put_nowait(frame)
        except asyncio.QueueFull:
            self.dropped += 1


class FoxgloveBridge:
    """``async with FoxgloveBridge(node, host="127.0.0.1", port=8765) as bridge:`` serves the
    node's graph to Foxglove/Lichtblick clients; ``port=0`` picks a free port
    (:attr:`port`)."""

    def __init__(
        self, node: Node, host: str = "127.0.0.1", port: int = 8765, *, name: str = "aiorobo"
    ) -> None:
        self.node = node
        self.host = host
        self.port = port
        self.name = name
        self._channels: dict[str, _Channel] = {}
        self._clients: set[_Client] = set()
        self._subscriptions: dict[int, GenericSubscription] = {}
        self._server: Server | None = None
        self._task_group: anyio.abc.TaskGroup | None = None
        self._next_id = 1

    # -- lifecycle ---------------------------------------------------------------------------

    async def __aenter__(self) -> FoxgloveBridge:
        from websockets.asyncio.server import serve

        try:
            self._server = await serve(
                self._handle,
                self.host,
                self.port,
                subprotocols=list(SUBPROTOCOLS),  # type: ignore[arg-type]
                select_subprotocol=_select_subprotocol,
                compression=None,
                max_size=1 << 20,
            )
        except OSError as exc:
            raise AioroboError(f"cannot listen on {self.host}:{self.port}: {exc}") from None
        self.port = int(next(iter(self._server.sockets)).getsockname()[1])
        self._task_group = anyio.create_task_group()
        await self._task_group.__aenter__()
        await self._task_group.start(self._watch_graph)
        return self

    async def __aexit__(self, *exc_info: Any) -> None:
        for sub in self._subscriptions.values():
            sub.close()
        if self._task_group is not None:
            self._task_group.cancel_scope.cancel()
            await self._task_group.__aexit__(None, None, None)
        if self._server is not None:
            self._server.close()
            await self._server.wait_closed()

    @property
    def topics(self) -> list[str]:
        """Topics advertised now."""
        return sorted(self._channels)

    # -- graph -> channels -------------------------------------------------------------------

    async def _watch_graph(self, *, task_status: anyio.abc.TaskStatus[None]) -> None:
        graph = self.node.graph
        changes = graph.changes()
        for topic in graph.topic_names_and_types():
            self._advertise(topic)
        task_status.started()
        async for event in changes:
            endpoint = event.endpoint
            if endpoint is None or endpoint.kind is not EndpointKind.PUBLISHER:
                continue
            if event.kind is GraphEventKind.ENDPOINT_ADDED:
                self._advertise(endpoint.name)
            elif event.kind is GraphEventKind.ENDPOINT_REMOVED and not graph.publishers(
                endpoint.name
            ):
                self._unadvertise(endpoint.name)

    def _advertise(self, topic: str) -> None:
        from aiorobo.bag import type_definition

        if topic in self._channels:
            return
        publishers = self.node.graph.publishers(topic)
        if not publishers or topic.startswith("/_aiorobo"):
            return
        type_name = publishers[0].type_name
        definition, _ = type_definition(type_name)
        if not definition:
            self.node.logger.warning("foxglove: %s has type %s, unknown here", topic, type_name)
            return
        channel = _Channel(self._next_id, topic, type_name, definition)
        self._next_id += 1
        self._channels[topic] = channel
        frame = json.dumps({"op": "advertise", "channels": [channel.advertisement()]})
        for client in self._clients:
            client.send(frame)

    def _unadvertise(self, topic: str) -> None:
        channel = self._channels.pop(topic, None)
        if channel is None:
            return
        sub = self._subscriptions.pop(channel.id, None)
        if sub is not None:
            sub.close()
        frame = json.dumps({"op": "unadvertise", "channelIds": [channel.id]})
        for client in self._clients:
            for sid in [s for s, c in client.subscriptions.items() if c == channel.id]:
                del client.subscriptions[sid]
            client.send(frame)

    # -- topics -> clients -------------------------------------------------------------------

    def _channel_by_id(self, channel_id: int) -> _Channel | None:
        return next((c for c in self._channels.values() if c.id == channel_id), None)

    def _ensure_subscription(self, channel: _Channel) -> None:
        from aiorobo.bag import adapt_qos

        if channel.id in self._subscriptions:
            return
        qos = adapt_qos([p.qos for p in self.node.graph.publishers(channel.topic)], 100)
        sub = self.node.create_generic_subscription(channel.topic, channel.type_name, qos)
        self._subscriptions[channel.id] = sub
        assert self._task_group is not None
        self._task_group.start_soon(self._forward, channel, sub)

    def _release_unused(self) -> None:
        used = {c for client in self._clients for c in client.subscriptions.values()}
        for channel_id in [c for c in self._subscriptions if c not in used]:
            self._subscriptions.pop(channel_id).close()

    async def _forward(self, channel: _Channel, sub: GenericSubscription) -> None:
        try:
            async for raw, info in sub.with_info():
                stamp = info.received_timestamp or time.time_ns()
                for client in self._clients:
                    for sid, cid in client.subscriptions.items():
                        if cid == channel.id:
                            client.send(_FRAME_HEAD.pack(_MESSAGE_DATA, sid, stamp) + raw.data)
        except ClosedError:
            return

    # -- connections -------------------------------------------------------------------------

    async def _handle(self, connection: ServerConnection) -> None:
        client = _Client(connection)
        self._clients.add(client)
        client.send(
            json.dumps(
                {
                    "op": "serverInfo",
                    "name": self.name,
                    "capabilities": [],
                    "supportedEncodings": ["cdr"],
                    "metadata": {},
                    "sessionId": str(time.time_ns()),
                }
            )
        )
        advertised = [c.advertisement() for c in self._channels.values()]
        if advertised:
            client.send(json.dumps({"op": "advertise", "channels": advertised}))
        sender = asyncio.ensure_future(_send_loop(client))
        try:
            async for frame in connection:
                if isinstance(frame, str):
                    self._on_request(client, frame)
        except Exception:  # a dropped connection ends the session
            pass
        finally:
            sender.cancel()
            self._clients.discard(client)
            self._release_unused()

    def _on_request(self, client: _Client, frame: str) -> None:
        try:
            request = json.loads(frame)
            op = request["op"]
        except (ValueError, KeyError, TypeError):
            client.send(_status(2, "invalid request: expected a JSON object with an 'op'"))
            return
        if op == "subscribe":
            for item in request.get("subscriptions", []):
                channel = self._channel_by_id(int(item.get("channelId", -1)))
                if channel is None:
                    client.send(_status(1, f"unknown channel {item.get('channelId')}"))
                    continue
                client.subscriptions[int(item["id"])] = channel.id
                self._ensure_subscription(channel)
        elif op == "unsubscribe":
            for sid in request.get("subscriptionIds", []):
                client.subscriptions.pop(int(sid), None)
            self._release_unused()
        else:
            client.send(_status(1, f"unsupported operation {op!r}"))


def _status(level: int, message: str) -> str:
    return json.dumps({"op": "status", "level": level, "message": message})


def _select_subprotocol(connection: Any, offered: Any) -> Any:
    """Echo the first name the client offers that we know (both are the same protocol);
    refuse a client that offers neither (HTTP 400)."""
    from websockets.exceptions import NegotiationError

    for name in offered:
        if name in SUBPROTOCOLS:
            return name
    raise NegotiationError(f"offer one of the subprotocols {', '.join(SUBPROTOCOLS)}")


async def _send_loop(client: _Client) -> None:
    while True:
        frame = await client.queue.get()
        await client.connection.send(frame)


async def serve_foxglove(node: Node, host: str = "127.0.0.1", port: int = 8765) -> None:
    """Serve ``node``'s graph to Foxglove clients until cancelled."""
    async with FoxgloveBridge(node, host, port) as bridge:
        node.logger.info("foxglove bridge on ws://%s:%d", host, bridge.port)
        await anyio.sleep_forever()
