"""Zenoh TLS (mutual, certificates made by the test) and access control through aiorobo's
Zenoh configuration: a session without a trusted certificate can neither publish nor read a
protected topic, through the router or connected to a peer directly. Loopback only."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import anyio
import pytest
import zenoh

import aiorobo
from aiorobo import Context, Node
from aiorobo.testing import wait_until
from aiorobo.testing.processes import free_port, stop_process
from aiorobo.transport.zenoh._keys import data_key, dds_type_name
from interfaces.std_msgs.msg import String
from tests.reliability.security_helpers import access_control, make_certs, tls_settings

pytestmark = pytest.mark.anyio
NO_MULTICAST = {"scouting/multicast/enabled": False}
STRING = dds_type_name("std_msgs/msg/String")


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


def _nested(flat: dict[str, Any]) -> dict[str, Any]:
    tree: dict[str, Any] = {}
    for path, value in flat.items():
        *parents, leaf = path.split("/")
        node = tree
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


def _start_router(config_file: Path) -> subprocess.Popen[str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "aiorobo.cli", "router", "--config", str(config_file)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    line = proc.stdout.readline()
    if "listening on" not in line:
        stop_process(proc)
        raise AssertionError(f"the TLS router did not start: {line!r}")
    return proc


class Intruder:
    """A raw Zenoh client with a certificate of the right CA but an untrusted name."""

    def __init__(self, certs: Path, endpoint: str) -> None:
        config = zenoh.Config()
        settings = {"mode": "client", "connect/endpoints": [endpoint], **NO_MULTICAST,
                    "listen/endpoints": [], **tls_settings(certs, "intruder")}  # fmt: skip
        for key, value in settings.items():
            config.insert_json5(key, json.dumps(value))
        self.session = zenoh.open(config)
        self.seen: dict[str, int] = {"secret": 0, "public": 0}
        self._subs = [
            self.session.declare_subscriber(f"0/{topic}/**", self._counter(topic))
            for topic in self.seen
        ]

    def _counter(self, topic: str) -> Any:
        def count(_sample: zenoh.Sample) -> None:
            self.seen[topic] += 1

        return count

    def forge(self, topic: str, seq: int) -> None:
        key = data_key(0, topic, STRING, aiorobo.type_hash(String))
        attachment = struct.pack("<qqB16s", seq, time.time_ns(), 16, bytes(16))
        self.session.put(key, aiorobo.serialize(String(data="forged")), attachment=attachment)

    def close(self) -> None:
        self.session.close()


async def _wait(predicate: Any, timeout: float = 30.0) -> None:
    await wait_until(predicate, timeout=timeout)


async def test_untrusted_session_can_neither_publish_nor_read(tmp_path: Path) -> None:
    certs = make_certs(tmp_path, ["router", "node", "intruder"])
    acl = access_control(["router", "node"], ["0/public/**", "0/public_in/**"])
    router_port, peer_port = free_port(), free_port()
    router_ep, peer_ep = f"tls/127.0.0.1:{router_port}", f"tls/127.0.0.1:{peer_port}"
    router_file = tmp_path / "router.json5"
    router_file.write_text(json.dumps(_nested({
        "mode": "router", "listen/endpoints": [router_ep], "connect/endpoints": [],
        **NO_MULTICAST, "scouting/gossip/enabled": True, "scouting/delay": 0,
        **tls_settings(certs, "router"), "access_control": acl,
    })))  # fmt: skip
    node_config = {**NO_MULTICAST, **tls_settings(certs, "node"), "access_control": acl}
    router = _start_router(router_file)
    intruders: list[Intruder] = []
    try:
        async with (
            Context("zenoh", connect=[router_ep], listen=[peer_ep], config=node_config) as a,
            Context("zenoh", connect=[router_ep], listen=["tls/127.0.0.1:0"],
                    config=node_config) as b,
            Node("a", context=a) as node_a,
            Node("b", context=b) as node_b,
        ):  # fmt: skip
            secret = node_a.create_publisher(String, "/secret", qos=10)
            public = node_a.create_publisher(String, "/public", qos=10)
            secret_in = node_a.create_subscription(String, "/secret_in", qos=100)
            public_in = node_a.create_subscription(String, "/public_in", qos=100)
            trusted = node_b.create_subscription(String, "/secret", qos=100)
            assert await secret.wait_for_subscribers(1, timeout=5)

            async def publish() -> None:
                while True:
                    await secret.publish(String(data="secret"))
                    await public.publish(String(data="public"))
                    await anyio.sleep(0.02)

            async with anyio.create_task_group() as tg:
                tg.start_soon(publish)
                await _wait(lambda: trusted.statistics().received >= 3)  # trusted: it works
                for endpoint in (router_ep, peer_ep):  # through the router, then directly
                    intruder = Intruder(certs, endpoint)
                    intruders.append(intruder)
                    in_before = public_in.statistics().received
                    await _wait(lambda i=intruder: i.seen["public"] >= 5)  # it is connected
                    for seq in range(1, 21):
                        intruder.forge("/secret_in", seq)
                        intruder.forge("/public_in", seq)
                    await _wait(lambda b=in_before: public_in.statistics().received >= b + 20)
                    await anyio.sleep(0.3)
                    assert intruder.seen["secret"] == 0, endpoint  # cannot read
                    assert secret_in.statistics().received == 0, endpoint  # cannot publish
                tg.cancel_scope.cancel()
            assert trusted.statistics().received > 10
    finally:
        for intruder in intruders:
            intruder.close()
        stop_process(router)


async def test_a_certificate_of_another_ca_cannot_connect(tmp_path: Path) -> None:
    ours, theirs = tmp_path / "ours", tmp_path / "theirs"
    ours.mkdir()
    theirs.mkdir()
    make_certs(ours, ["node"])
    make_certs(theirs, ["intruder"])
    endpoint = f"tls/127.0.0.1:{free_port()}"
    config = {**NO_MULTICAST, **tls_settings(ours, "node")}
    async with (
        Context("zenoh", connect=[], listen=[endpoint], config=config) as ctx,
        Node("guarded", context=ctx) as node,
    ):
        node.create_publisher(String, "/secret", qos=10)
        settings = {"mode": "client", "connect/endpoints": [endpoint], **NO_MULTICAST,
                    **tls_settings(theirs, "intruder")}  # fmt: skip
        zconfig = zenoh.Config()
        for key, value in settings.items():
            zconfig.insert_json5(key, json.dumps(value))
        with pytest.raises(zenoh.ZError):  # the TLS handshake fails: no session at all
            session = await anyio.to_thread.run_sync(zenoh.open, zconfig)
            session.close()
