"""rmw_zenoh's graph liveliness tokens and the GIDs derived from them (pure).

- node: ``@ros2_lv/<domain>/<zid>/<nid>/<nid>/NN/<enclave>/<ns>/<name>``
- entity: ``@ros2_lv/<domain>/<zid>/<nid>/<eid>/<KIND>/<enclave>/<ns>/<name>/<topic>/<dds
  type>/<type hash>/<qos>`` with KIND ``MP``, ``MS``, ``SS`` or ``SC``.

Names are mangled (``/`` -> ``%``). An endpoint's GID is XXH3-128 of its token, low half first.
"""

from __future__ import annotations

from dataclasses import dataclass

import xxhash

from aiorobo.qos import QoS
from aiorobo.transport._graph import EndpointKind
from aiorobo.transport.zenoh._keys import demangle, mangle
from aiorobo.transport.zenoh._qos_chunk import encode_qos, parse_qos

__all__ = [
    "KIND_OF",
    "LIVELINESS_PREFIX",
    "NODE",
    "TokenInfo",
    "entity_token",
    "gid_of",
    "node_token",
    "parse_token",
]

LIVELINESS_PREFIX = "@ros2_lv"
NODE = "NN"
#: token kind chunk for each endpoint kind
KIND_OF = {
    EndpointKind.PUBLISHER: "MP",
    EndpointKind.SUBSCRIPTION: "MS",
    EndpointKind.SERVICE: "SS",
    EndpointKind.CLIENT: "SC",
}
_ENDPOINT_OF = {chunk: kind for kind, chunk in KIND_OF.items()}


@dataclass(frozen=True, slots=True)
class TokenInfo:
    """What a parsed token says. ``kind`` is None for a node token."""

    domain_id: int
    zid: str
    nid: int
    eid: int
    kind: EndpointKind | None
    enclave: str
    namespace: str
    node_name: str
    topic: str = ""
    dds_type: str = ""
    type_hash: str = ""
    qos: QoS | None = None


def node_token(
    domain_id: int, zid: str, nid: int, namespace: str, name: str, enclave: str = "/"
) -> str:
    """The liveliness token of a node."""
    return (
        f"{LIVELINESS_PREFIX}/{domain_id}/{zid}/{nid}/{nid}/{NODE}/"
        f"{mangle(enclave)}/{mangle(namespace)}/{name}"
    )


def entity_token(
    domain_id: int,
    zid: str,
    nid: int,
    eid: int,
    kind: EndpointKind,
    namespace: str,
    node_name: str,
    topic: str,
    dds_type: str,
    type_hash: str,
    qos: QoS,
    enclave: str = "/",
) -> str:
    """The liveliness token of a publisher, subscription, server or client."""
    return (
        f"{LIVELINESS_PREFIX}/{domain_id}/{zid}/{nid}/{eid}/{KIND_OF[kind]}/"
        f"{mangle(enclave)}/{mangle(namespace)}/{node_name}/{mangle(topic)}/"
        f"{dds_type}/{type_hash}/{encode_qos(qos)}"
    )


def parse_token(token: str) -> TokenInfo:
    """The fields of a node or entity token; raises ValueError if it is not one."""
    chunks = token.split("/")
    if len(chunks) < 9 or chunks[0] != LIVELINESS_PREFIX or not all(chunks):
        raise ValueError(f"not an rmw_zenoh liveliness token: {token!r}")
    domain, zid, nid, eid, kind_chunk, enclave, namespace, name = chunks[1:9]
    common = (int(domain), zid, int(nid), int(eid))
    if kind_chunk == NODE:
        if len(chunks) != 9:
            raise ValueError(f"a node token has 9 chunks: {token!r}")
        return TokenInfo(*common, None, demangle(enclave), demangle(namespace), name)
    kind = _ENDPOINT_OF.get(kind_chunk)
    if kind is None or len(chunks) < 13:
        raise ValueError(f"not an rmw_zenoh entity token: {token!r}")
    topic, dds_type, type_hash, qos = chunks[9:13]
    return TokenInfo(
        *common,
        kind,
        demangle(enclave),
        demangle(namespace),
        name,
        demangle(topic),
        dds_type,
        type_hash,
        parse_qos(qos),
    )


def gid_of(token: str) -> bytes:
    """The 16-byte GID rmw_zenoh derives from a token (XXH3-128, low 64 bits first, LE)."""
    return xxhash.xxh3_128_intdigest(token.encode()).to_bytes(16, "little")
