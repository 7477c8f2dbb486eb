"""A raw zenoh-python peer in rmw_zenoh's format, as an rcl node would appear (no aiorobo node).

``rmw_peer.py ENDPOINT DOMAIN [--describe] [--best-effort]``: node ``/raw_node`` publishes
``zt_pkg/msg/Reading`` (a type the other processes do not have) on ``/readings`` at 20 Hz,
with its liveliness tokens and 33-byte attachments (``--best-effort``: as a BEST_EFFORT
publisher, SensorDataQoS's reliability, in its token and its Zenoh publisher); with
``--describe`` it also serves
``/raw_node/get_type_description`` as rcl does. Prints ``ready``; exits after 60 s or on stdin
EOF. The CDR of its messages and replies comes from aiorobo's codec (only the bytes matter).
"""

from __future__ import annotations

import sys
import threading
import time

import zenoh

from aiorobo import interface_from_definition, serialize
from aiorobo.qos import QoS, Reliability
from aiorobo.transport._graph import EndpointKind
from aiorobo.transport.zenoh._attachment import pack_attachment, unpack_attachment
from aiorobo.transport.zenoh._config import session_config
from aiorobo.transport.zenoh._keys import data_key, dds_type_name
from aiorobo.transport.zenoh._tokens import entity_token, gid_of, node_token
from interfaces.type_description_interfaces.msg import (
    Field,
    FieldType,
    IndividualTypeDescription,
    TypeDescription,
    TypeSource,
)
from interfaces.type_description_interfaces.srv import GetTypeDescription

TYPE = "zt_pkg/msg/Reading"
SOURCE = "# a reading\nfloat64 value\nstring label\n"


def main(endpoint: str, domain: int, describe: bool, best_effort: bool = False) -> None:
    reading = interface_from_definition(TYPE, SOURCE)
    session = zenoh.open(session_config(connect=[endpoint]))
    zid = str(session.zid())
    liveliness = session.liveliness()
    tokens = [liveliness.declare_token(node_token(domain, zid, 0, "/", "raw_node"))]

    def token(
        eid: int, kind: EndpointKind, name: str, type_name: str, type_hash: str, qos: QoS = QoS()
    ) -> str:
        text = entity_token(
            domain, zid, 0, eid, kind, "/", "raw_node", name, dds_type_name(type_name),
            type_hash, qos,
        )  # fmt: skip
        tokens.append(liveliness.declare_token(text))
        return text

    topic_key = data_key(domain, "/readings", dds_type_name(TYPE), reading.__ros_hash__)
    reliability = Reliability.BEST_EFFORT if best_effort else Reliability.RELIABLE
    pub = session.declare_publisher(
        topic_key,
        reliability=zenoh.Reliability.BEST_EFFORT if best_effort else zenoh.Reliability.RELIABLE,
    )
    pub_qos = QoS(depth=10, reliability=reliability)
    gid = gid_of(token(1, EndpointKind.PUBLISHER, "/readings", TYPE, reading.__ros_hash__, pub_qos))
    queryable = None
    if describe:
        service = "/raw_node/get_type_description"
        srv_hash = GetTypeDescription.__ros_hash__
        srv_type = "type_description_interfaces/srv/GetTypeDescription"
        key = data_key(domain, service, dds_type_name(srv_type), srv_hash)
        token(2, EndpointKind.SERVICE, service, srv_type, srv_hash)
        description = TypeDescription(
            type_description=IndividualTypeDescription(
                type_name=TYPE,
                fields=[
                    Field(name="value", type=FieldType(type_id=11)),
                    Field(name="label", type=FieldType(type_id=17)),
                ],
            )
        )

        def on_query(query: zenoh.Query) -> None:
            # the reply carries the request's sequence number and the client's GID
            assert query.attachment is not None
            seq, _stamp, client = unpack_attachment(query.attachment.to_bytes())
            response = GetTypeDescription.Response(
                successful=True,
                type_description=description,
                type_sources=[TypeSource(type_name=TYPE, encoding="msg", raw_file_contents=SOURCE)],
            )
            query.reply(
                key, serialize(response), attachment=pack_attachment(seq, time.time_ns(), client)
            )

        queryable = session.declare_queryable(key, on_query, complete=True)
    print("ready", flush=True)
    stop = threading.Event()

    def stop_at_eof() -> None:
        sys.stdin.read()
        stop.set()

    threading.Thread(target=stop_at_eof, daemon=True).start()
    seq = 0
    deadline = time.monotonic() + 60
    while not stop.wait(0.05) and time.monotonic() < deadline:
        seq += 1
        msg = reading(value=float(seq), label=f"reading {seq}")
        pub.put(serialize(msg), attachment=pack_attachment(seq, time.time_ns(), gid))
    for entity in (*tokens, queryable, pub):
        if entity is not None:
            entity.undeclare()
    session.close()


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), "--describe" in sys.argv, "--best-effort" in sys.argv)
