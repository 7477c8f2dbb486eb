"""Opening the DDS domain and participant (the one place that does, so tests can check it).

A process holds one Cyclone domain per domain id; transports of the same process on the same
domain share it (and so must agree on its configuration), each with a participant of its own.
"""

from __future__ import annotations

import threading
from typing import Any

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import Domain, DomainParticipant

from aiorobo._errors import TransportError
from aiorobo.transport.dds._entities import delete_entity
from aiorobo.transport.dds._names import format_user_data

__all__ = ["close_participant", "open_participant"]

_lock = threading.Lock()
_domains: dict[int, tuple[Any, str, int]] = {}


def open_participant(domain_id: int, config: str, enclave: str) -> Any:
    """A participant on ``domain_id`` with the configuration ``config``.

    The participant's USER_DATA is ``enclave=<enclave>;``, as rmw writes it.
    """
    with _lock:
        known = _domains.get(domain_id)
        if known is not None and known[1] != config:
            raise TransportError(
                f"DDS domain {domain_id} is already open in this process with another "
                "configuration; use the same discovery settings for every context on it"
            )
        try:
            domain = known[0] if known is not None else Domain(domain_id, config)
            participant = DomainParticipant(
                domain_id, qos=Qos(Policy.Userdata(format_user_data(enclave=enclave)))
            )
        except Exception as exc:
            raise TransportError(
                f"cannot open a DDS participant on domain {domain_id}: {exc} "
                "(check CYCLONEDDS_URI and the discovery settings)"
            ) from exc
        _domains[domain_id] = (domain, config, (known[2] if known else 0) + 1)
        return participant


def close_participant(domain_id: int, participant: Any) -> None:
    """Delete ``participant``; the domain with the last one of the process."""
    delete_entity(participant)
    with _lock:
        known = _domains.get(domain_id)
        if known is None:
            return
        if known[2] <= 1:
            del _domains[domain_id]
            delete_entity(known[0])
        else:
            _domains[domain_id] = (known[0], known[1], known[2] - 1)
