"""tf over topics: :class:`TransformListener`, :class:`TransformBroadcaster`,
:class:`StaticTransformBroadcaster`, and :func:`buffer_for` (the short form on a node).

The topics, types and QoS are tf2_ros's: ``/tf`` (``tf2_msgs/TFMessage``, depth 100) and
``/tf_static`` (reliable, transient local; depth 1 on a broadcaster, which republishes all of
its static frames in one message; depth 100 on a listener, so that a late joiner receives the
latched message of every static broadcaster).
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable
from typing import Any

from aiorobo.qos import Durability, QoS, Reliability
from aiorobo.tf._buffer import Buffer

__all__ = [
    "DYNAMIC_BROADCASTER_QOS",
    "DYNAMIC_LISTENER_QOS",
    "STATIC_BROADCASTER_QOS",
    "STATIC_LISTENER_QOS",
    "TF_STATIC_TOPIC",
    "TF_TOPIC",
    "StaticTransformBroadcaster",
    "TransformBroadcaster",
    "TransformListener",
    "buffer_for",
]

TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"
DYNAMIC_LISTENER_QOS = QoS(depth=100)
STATIC_LISTENER_QOS = QoS(
    depth=100, reliability=Reliability.RELIABLE, durability=Durability.TRANSIENT_LOCAL
)
DYNAMIC_BROADCASTER_QOS = QoS(depth=100)
STATIC_BROADCASTER_QOS = QoS(
    depth=1, reliability=Reliability.RELIABLE, durability=Durability.TRANSIENT_LOCAL
)
UNKNOWN_PUBLISHER = "unknown_publisher"


def _tf_message() -> Any:
    from interfaces.tf2_msgs.msg import TFMessage

    return TFMessage


class TransformListener:
    """Fills ``buffer`` from ``/tf`` and ``/tf_static`` as seen by ``node``.

    Works on a running node and on one not started yet (the subscriptions are declared and
    created when it starts). Each transform's broadcaster (for ``all_frames``) is the node
    that published it. ``static_only=True`` listens to ``/tf_static`` only.
    """

    def __init__(
        self,
        node: Any,
        buffer: Buffer,
        *,
        qos: QoS | int | None = None,
        static_qos: QoS | int | None = None,
        static_only: bool = False,
    ) -> None:
        self.node = node
        self.buffer = buffer
        self._names: dict[bytes, str] = {}
        self._subscriptions: list[Any] = []
        message = _tf_message()
        if not static_only:
            node.subscription(message, TF_TOPIC, qos=qos or DYNAMIC_LISTENER_QOS)(
                self._follow_dynamic
            )
        node.subscription(message, TF_STATIC_TOPIC, qos=static_qos or STATIC_LISTENER_QOS)(
            self._follow_static
        )

    async def _follow_dynamic(self, subscription: Any) -> None:
        await self._follow(subscription, False)

    async def _follow_static(self, subscription: Any) -> None:
        await self._follow(subscription, True)

    async def _follow(self, subscription: Any, is_static: bool) -> None:
        self._subscriptions.append(subscription)
        buffer = self.buffer
        names = self._names
        async for message, info in subscription.with_info():
            gid = info.publisher_gid
            authority = names.get(gid) or self._authority(subscription.topic, gid)
            buffer.set_transforms(message.transforms, authority, is_static)

    def _authority(self, topic: str, gid: bytes) -> str:
        """The node that owns the publisher ``gid`` (remembered once found)."""
        try:
            publishers = self.node.graph.publishers(topic)
        except Exception:  # a graph that cannot answer must not stop the listener
            return UNKNOWN_PUBLISHER
        for endpoint in publishers:
            if endpoint.gid == gid:
                self._names[gid] = endpoint.node_fqn
                return str(endpoint.node_fqn)
        return UNKNOWN_PUBLISHER

    def close(self) -> None:
        """Stop listening (the node's close does it too)."""
        for subscription in self._subscriptions:
            subscription.close()
        self._subscriptions.clear()


class TransformBroadcaster:
    """Publishes transforms on ``/tf`` (tf2_ros's QoS: depth 100)."""

    def __init__(self, node: Any, qos: QoS | int | None = None) -> None:
        self.node = node
        self.qos = qos or DYNAMIC_BROADCASTER_QOS
        self._publisher: Any = None
        if node.running:
            self._create()

    def _create(self) -> Any:
        if self._publisher is None:
            self._publisher = self.node.create_publisher(_tf_message(), TF_TOPIC, self.qos)
        return self._publisher

    @property
    def publisher(self) -> Any:
        """The ``/tf`` publisher (created on first use when the node was not running)."""
        return self._create()

    async def send_transform(self, transforms: Any) -> None:
        """Publish one ``TransformStamped`` or a list of them in one ``TFMessage``."""
        await self._create().publish(_tf_message()(transforms=_as_list(transforms)))

    def send_transform_nowait(self, transforms: Any) -> None:
        """:meth:`send_transform` without waiting (raises WouldBlock under backpressure)."""
        self._create().publish_nowait(_tf_message()(transforms=_as_list(transforms)))


class StaticTransformBroadcaster:
    """Publishes static transforms on ``/tf_static`` (reliable, transient local, depth 1).

    Every call republishes all the static frames this broadcaster was given in one
    ``TFMessage`` (a new transform for a child frame replaces the old one), so that the one
    latched message carries them all, as tf2_ros does.
    """

    def __init__(self, node: Any, qos: QoS | int | None = None) -> None:
        self.node = node
        self.qos = qos or STATIC_BROADCASTER_QOS
        self._frames: dict[str, Any] = {}
        self._publisher: Any = None
        if node.running:
            self._create()

    def _create(self) -> Any:
        if self._publisher is None:
            self._publisher = self.node.create_publisher(_tf_message(), TF_STATIC_TOPIC, self.qos)
        return self._publisher

    @property
    def publisher(self) -> Any:
        """The ``/tf_static`` publisher (created on first use when the node was not
        running)."""
        return self._create()

    def _message(self, transforms: Any) -> Any:
        for transform in _as_list(transforms):
            self._frames[transform.child_frame_id] = transform
        return _tf_message()(transforms=list(self._frames.values()))

    async def send_transform(self, transforms: Any) -> None:
        """Add (or replace) static transforms and publish all of them."""
        await self._create().publish(self._message(transforms))

    def send_transform_nowait(self, transforms: Any) -> None:
        """:meth:`send_transform` without waiting."""
        self._create().publish_nowait(self._message(transforms))


def _as_list(transforms: Any) -> list[Any]:
    if isinstance(transforms, Iterable) and not hasattr(transforms, "child_frame_id"):
        return list(transforms)
    return [transforms]


_BUFFERS: weakref.WeakKeyDictionary[Any, Buffer] = weakref.WeakKeyDictionary()


def buffer_for(node: Any, cache_time: float = 10.0) -> Buffer:
    """The node's transform buffer, filled by a listener: made on the first call, the same
    one after (the short form of ``Buffer`` + ``TransformListener``; works before the node
    starts, in decorator style, and while it runs)."""
    buffer = _BUFFERS.get(node)
    if buffer is None:
        buffer = Buffer(cache_time, logger=node.logger)
        TransformListener(node, buffer)
        _BUFFERS[node] = buffer
    return buffer
