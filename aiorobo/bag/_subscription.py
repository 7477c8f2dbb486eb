"""A generic subscription that also learns the types of publishers matched while it is being
created (``GenericSubscription`` records types only after its constructor has run, so a
publisher that already exists when it is created would otherwise be unknown)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from aiorobo._topic import GenericSubscription, Subscription
from aiorobo.qos import QoS
from aiorobo.transport._base import EndpointEvent, Matched

if TYPE_CHECKING:
    from aiorobo._node import Node

__all__ = ["create_raw_subscription"]


class _RawSubscription(GenericSubscription):
    def __init__(self, node: Node, name: str, qos: QoS, type_name: str | None = None) -> None:
        self._early: dict[bytes, str] = {}
        super().__init__(node, name, qos, type_name)
        self._types.update(self._early)

    def _on_event(self, event: EndpointEvent) -> None:
        if "_types" in self.__dict__:
            super()._on_event(event)
            return
        if isinstance(event, Matched) and event.change > 0:  # during the base constructor
            self._early[event.remote.gid] = event.remote.type_name
        Subscription._on_event(self, event)


def create_raw_subscription(
    node: Node, topic: str, qos: QoS, type_name: str | None = None
) -> GenericSubscription:
    """``node.create_generic_subscription(topic, type_name, qos)``, safe to create while
    publishers exist; closed with the node."""
    node._require_running()
    sub = _RawSubscription(node, node.resolve_topic_name(topic), qos, type_name)
    node._endpoints.append(sub)
    return sub
