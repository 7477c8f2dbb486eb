"""What publishers, subscriptions, servers and clients share: listeners that hand DDS
statuses to the loop as aiorobo events, remote endpoint lookup, and entity deletion."""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from cyclonedds.core import Listener

from aiorobo.events import (
    DeadlineMissed,
    EndpointEvent,
    IncompatibleQoS,
    LivelinessChanged,
    LivelinessLost,
    Matched,
)
from aiorobo.qos import Policy as QoSPolicy
from aiorobo.qos import QoS, check_compatibility
from aiorobo.transport._graph import EndpointInfo, EndpointKind
from aiorobo.transport.dds._loop import on_dds_thread
from aiorobo.transport.dds._qos import POLICY_IDS

if TYPE_CHECKING:
    from aiorobo.transport.dds._host import DdsHost

__all__ = ["MatchState", "delete_entity", "event_listener"]


def delete_entity(entity: Any) -> None:
    """Delete a DDS entity now (not when Python collects it); twice is harmless."""
    with contextlib.suppress(Exception):
        entity.__del__()


class MatchState:
    """An endpoint's matched count and the events DDS statuses turn into (on the loop)."""

    def __init__(
        self,
        transport: DdsHost,
        info: EndpointInfo,
        on_event: Callable[[EndpointEvent], None],
        on_unmatched_all: Callable[[], None] | None = None,
    ) -> None:
        self.transport = transport
        self.info = info
        self.on_event = on_event
        self.on_unmatched_all = on_unmatched_all
        self.count = 0
        self.closed = False
        #: the DDS reader or writer whose statuses these are (set once it exists)
        self.entity: Any = None

    def _remote(self, gid: bytes, dds_type: str = "") -> EndpointInfo:
        known = self.transport.graph.endpoint(gid)
        if known is not None:
            return known
        from aiorobo.transport.dds._names import ros_type_name

        type_name = ros_type_name(dds_type)
        for suffix in ("_Request", "_Response"):
            if type_name.endswith(suffix) and "/msg/" not in type_name:
                type_name = type_name[: -len(suffix)]
        kind = {
            EndpointKind.PUBLISHER: EndpointKind.SUBSCRIPTION,
            EndpointKind.SUBSCRIPTION: EndpointKind.PUBLISHER,
            EndpointKind.SERVICE: EndpointKind.CLIENT,
            EndpointKind.CLIENT: EndpointKind.SERVICE,
        }[self.info.kind]
        return dataclasses.replace(
            self.info, kind=kind, gid=gid, node_name="", node_namespace="",
            type_name=type_name or self.info.type_name,
        )  # fmt: skip

    def matched(self, current: int, change: int, gid: bytes, dds_type: str = "") -> None:
        """DDS reports ``current`` matched endpoints (``change`` since the last report)."""
        if self.closed:
            return
        self.count = current
        if change:
            self.on_event(Matched(current, change, self._remote(gid, dds_type)))
        if current == 0 and change < 0 and self.on_unmatched_all is not None:
            self.on_unmatched_all()

    def incompatible(self, total: int, policy_id: int) -> None:
        """DDS refused a counterpart for the QoS policy ``policy_id``."""
        if self.closed:
            return
        policy = POLICY_IDS.get(policy_id, QoSPolicy.RELIABILITY)
        remote = self._incompatible_remote(policy)
        reason = f"the {policy.value} of {remote.node_fqn or 'a remote endpoint'} is incompatible"
        self.on_event(IncompatibleQoS(policy, reason, remote, total))

    def _incompatible_remote(self, policy: QoSPolicy) -> EndpointInfo:
        mine = self.info
        wanted = (
            EndpointKind.SUBSCRIPTION
            if mine.kind is EndpointKind.PUBLISHER
            else EndpointKind.PUBLISHER
        )
        for other in self.transport.graph.endpoints(wanted, mine.name):
            pub, sub = (mine.qos, other.qos) if wanted is EndpointKind.SUBSCRIPTION else (
                other.qos, mine.qos)  # fmt: skip
            if any(p.policy is policy for p in check_compatibility(pub, sub)):
                return other
        return dataclasses.replace(mine, kind=wanted, gid=b"\0" * 16, qos=QoS())


def _matched_of_handle(entity: Any, handle: int, *, writer: bool) -> tuple[bytes, str]:
    try:
        data = (
            entity.get_matched_subscription_data(handle)
            if writer
            else entity.get_matched_publication_data(handle)
        )
    except Exception:
        data = None
    if data is None:
        return (handle & 0xFFFFFFFFFFFFFFFF).to_bytes(8, "little") + b"\0" * 8, ""
    return bytes(data.key.bytes), str(data.type_name)


def event_listener(
    state: MatchState, *, writer: bool, on_data: Callable[[Any], None] | None = None
) -> Listener:
    """A listener that forwards this endpoint's statuses to ``state`` on the loop.

    ``on_data`` runs on Cyclone's thread when data arrives (it must only queue work).
    """
    call = state.transport.caller.call_soon

    def on_matched(entity: Any, status: Any) -> None:
        last = status.last_subscription_handle if writer else status.last_publication_handle
        handle = int(last) & 0xFFFFFFFFFFFFFFFF
        current, change = int(status.current_count), int(status.current_count_change)

        def on_loop() -> None:  # the entity exists by now (a match may come during creation)
            gid, dds_type = (
                _matched_of_handle(state.entity, handle, writer=writer)
                if handle
                else (b"\0" * 16, "")
            )
            state.matched(current, change, gid, dds_type)

        call(on_loop)

    def on_incompatible(_entity: Any, status: Any) -> None:
        total, policy = int(status.total_count), int(status.last_policy_id)
        call(lambda: state.incompatible(total, policy))

    def on_deadline(_entity: Any, status: Any) -> None:
        total, change = int(status.total_count), int(status.total_count_change)
        call(lambda: state.on_event(DeadlineMissed(total, change)))

    kwargs: dict[str, Any] = {}
    if writer:
        kwargs["on_publication_matched"] = on_matched
        kwargs["on_offered_incompatible_qos"] = on_incompatible
        kwargs["on_offered_deadline_missed"] = on_deadline

        def on_lost(_entity: Any, status: Any) -> None:
            total, change = int(status.total_count), int(status.total_count_change)
            call(lambda: state.on_event(LivelinessLost(total, change)))

        kwargs["on_liveliness_lost"] = on_lost
    else:
        kwargs["on_subscription_matched"] = on_matched
        kwargs["on_requested_incompatible_qos"] = on_incompatible
        kwargs["on_requested_deadline_missed"] = on_deadline

        def on_liveliness(_entity: Any, status: Any) -> None:
            event = LivelinessChanged(
                int(status.alive_count),
                int(status.not_alive_count),
                int(status.alive_count_change),
                int(status.not_alive_count_change),
            )
            call(lambda: state.on_event(event))

        kwargs["on_liveliness_changed"] = on_liveliness
        if on_data is not None:
            kwargs["on_data_available"] = on_data
    return Listener(**{key: on_dds_thread(fn) for key, fn in kwargs.items()})  # type: ignore[no-untyped-call]
