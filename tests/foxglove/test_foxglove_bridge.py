"""The Foxglove bridge, tested with WebSocket clients offering each subprotocol name."""

from __future__ import annotations

import json
import struct
from typing import Any

import anyio
import pytest
from websockets.asyncio.client import connect
from websockets.exceptions import InvalidStatus

import aiorobo
from aiorobo import Node
from aiorobo.testing import wait_until
from aiorobo.tools.foxglove import FoxgloveBridge
from interfaces.geometry_msgs.msg import Point
from interfaces.std_msgs.msg import String

pytestmark = pytest.mark.anyio


@pytest.fixture
def anyio_backend() -> str:
    """websockets runs on asyncio only."""
    return "asyncio"


async def _json(ws: Any) -> dict[str, Any]:
    with anyio.fail_after(2):
        while True:
            frame = await ws.recv()
            if isinstance(frame, str):
                return dict(json.loads(frame))


async def _binary(ws: Any) -> bytes:
    with anyio.fail_after(2):
        while True:
            frame = await ws.recv()
            if isinstance(frame, bytes):
                return frame


@pytest.mark.parametrize("subprotocol", ["foxglove.sdk.v1", "foxglove.websocket.v1"])
async def test_client_subscribes_and_decodes_cdr(subprotocol: str) -> None:
    async with (
        aiorobo.Context() as ctx,
        Node("talker", context=ctx, parameter_services=False) as talker,
        Node("bridge", context=ctx, parameter_services=False) as node,
        FoxgloveBridge(node, port=0) as bridge,
    ):
        pub = talker.create_publisher(String, "chatter", 10)
        url = f"ws://127.0.0.1:{bridge.port}"
        async with connect(url, subprotocols=[subprotocol]) as ws:  # type: ignore[list-item]
            assert ws.subprotocol == subprotocol
            info = await _json(ws)
            assert info["op"] == "serverInfo" and "cdr" in info["supportedEncodings"]
            advertise = await _json(ws)
            assert advertise["op"] == "advertise"
            (channel,) = [c for c in advertise["channels"] if c["topic"] == "/chatter"]
            assert channel["encoding"] == "cdr" and channel["schemaEncoding"] == "ros2msg"
            assert channel["schemaName"] == "std_msgs/msg/String"
            assert channel["schema"] == aiorobo.message_definition(String)
            await ws.send(
                json.dumps(
                    {"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channel["id"]}]}
                )
            )
            assert await pub.wait_for_subscribers(1, timeout=2)
            await pub.publish(String(data="to foxglove"))
            frame = await _binary(ws)
            opcode, sid, stamp = struct.unpack_from("<BIQ", frame)
            assert (opcode, sid) == (1, 7) and stamp > 0
            assert frame[13:] == aiorobo.serialize(String(data="to foxglove"))
            assert aiorobo.deserialize(frame[13:], String).data == "to foxglove"

            # a topic appearing later is advertised live
            late = talker.create_publisher(Point, "late_point", 10)
            news = await _json(ws)
            assert news["op"] == "advertise"
            assert [c["topic"] for c in news["channels"]] == ["/late_point"]
            # and withdrawn when its publisher goes
            late.close()
            gone = await _json(ws)
            assert gone == {"op": "unadvertise", "channelIds": [news["channels"][0]["id"]]}
            await ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": [7]}))
            assert await _wait_for(lambda: pub.subscription_count == 0)


async def _wait_for(check: Any) -> bool:
    await wait_until(check)
    return True


async def test_unknown_subprotocol_is_refused_and_binds_loopback() -> None:
    async with (
        Node("bridge", parameter_services=False) as node,
        FoxgloveBridge(node, port=0) as bridge,
    ):
        assert bridge.host == "127.0.0.1"
        with pytest.raises(InvalidStatus):
            async with connect(
                f"ws://127.0.0.1:{bridge.port}",
                subprotocols=["something.else"],  # type: ignore[list-item]
            ):
                pass


async def test_cli_serves_and_stops_on_sigint() -> None:
    import re
    import signal
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "aiorobo.cli", "--transport", "memory", "foxglove", "--port", "0"],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stderr is not None
        line = await anyio.to_thread.run_sync(proc.stderr.readline)
        found = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
        assert found, line
        async with connect(
            f"ws://127.0.0.1:{found.group(1)}",
            subprotocols=["foxglove.websocket.v1"],  # type: ignore[list-item]
        ) as ws:
            assert (await _json(ws))["op"] == "serverInfo"
        proc.send_signal(signal.SIGINT)
        assert await anyio.to_thread.run_sync(lambda: proc.wait(timeout=5)) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
