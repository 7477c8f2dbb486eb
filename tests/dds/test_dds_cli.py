"""The command line, bags and the Foxglove bridge on DDS as on Zenoh: ``aiorobo --transport dds``
commands run as subprocesses (loopback-only configuration in their environment, in the same
private network namespace) against nodes of this process."""

from __future__ import annotations

import json
import os
import re
import signal
import struct
import subprocess
import sys
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

import anyio
import anyio.abc
import pytest

import aiorobo
from aiorobo import Context, Node
from interfaces.std_msgs.msg import String
from tests.dds.dds_helpers import dds_options, loopback_config, session_domain

pytestmark = pytest.mark.anyio
#: generous bounds for a loaded machine (each command is a new process discovering the graph)
WAIT = 60.0
COMMAND = [sys.executable, "-m", "aiorobo.cli", "--transport", "dds"]


def _env() -> dict[str, str]:
    """What a user sets to put the CLI on this test's DDS domain, loopback only."""
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(session_domain()),
        ROS_AUTOMATIC_DISCOVERY_RANGE="SYSTEM_DEFAULT",
        CYCLONEDDS_URI=loopback_config(),
    )
    env.pop("ROS_STATIC_PEERS", None)
    env.pop("AIOROBO_TRANSPORT", None)
    return env


async def _cli(*args: str) -> subprocess.CompletedProcess[bytes]:
    with anyio.fail_after(WAIT):
        return await anyio.run_process([*COMMAND, *args], env=_env(), check=False)


def _out(result: subprocess.CompletedProcess[bytes]) -> str:
    assert result.returncode == 0, (result.args, result.stdout, result.stderr)
    return result.stdout.decode()


async def _until(args: list[str], done: Callable[[str], bool]) -> str:
    """Run a command again until its output satisfies ``done`` (discovery takes a moment)."""
    with anyio.fail_after(WAIT):
        while True:
            result = await _cli(*args)
            if result.returncode == 0 and done(result.stdout.decode()):
                return result.stdout.decode()


@asynccontextmanager
async def _command(*args: str) -> AsyncIterator[anyio.abc.Process]:
    """A long-running ``aiorobo`` command; killed on the way out if it is still running."""
    process = await anyio.open_process([*COMMAND, *args], env=_env())
    try:
        yield process
    finally:
        if process.returncode is None:
            process.kill()
            await process.wait()


async def _interrupt(process: anyio.abc.Process) -> None:
    """Ctrl-C: the command ends cleanly (exit code 0)."""
    process.send_signal(signal.SIGINT)
    with anyio.fail_after(WAIT):
        assert await process.wait() == 0


@asynccontextmanager
async def _talker(name: str = "chatter") -> AsyncIterator[tuple[Node, Any, list[String]]]:
    """A node of this process publishing ``dds N`` on ``name`` every 20 ms (what it sent)."""
    sent: list[String] = []
    async with (
        Context("dds", **dds_options()) as ctx,
        Node("dds_talker", context=ctx, parameter_services=False) as node,
        anyio.create_task_group() as tg,
    ):
        pub = node.create_publisher(String, name, qos=10)

        async def talk() -> None:
            n = 0
            while True:
                msg = String(data=f"dds {n}")
                await pub.publish(msg)
                sent.append(msg)
                n += 1
                await anyio.sleep(0.02)  # the talker's rate (nothing waits on it)

        tg.start_soon(talk)
        yield node, pub, sent
        tg.cancel_scope.cancel()


async def test_topic_list_info_and_echo_across_processes() -> None:
    out: dict[str, str] = {}

    async def run(key: str, args: list[str], done: Callable[[str], bool]) -> None:
        out[key] = await _until(args, done)

    async with _talker(), anyio.create_task_group() as tg:
        tg.start_soon(run, "list", ["topic", "list", "-t"], lambda out: "/chatter" in out)
        tg.start_soon(run, "info", ["topic", "info", "/chatter", "-v"], lambda o: "dds_talker" in o)
        tg.start_soon(run, "echo", ["topic", "echo", "/chatter", "--once"], bool)
    assert "/chatter [std_msgs/msg/String]" in out["list"].splitlines()
    info = out["info"]
    assert info.startswith("Type: std_msgs/msg/String\nPublisher count: 1\n"), info
    assert "Node name: dds_talker" in info and "Endpoint type: PUBLISHER" in info
    assert "Reliability: RELIABLE" in info and "History (Depth): KEEP_LAST (10)" in info
    assert re.fullmatch(r"data: dds \d+\n---\n", out["echo"]), out["echo"]


async def test_bag_record_and_play_across_processes(tmp_path: Path) -> None:
    bag = tmp_path / "dds_bag"
    async with (
        _talker() as (_node, pub, sent),
        _command("bag", "record", "/chatter", "-o", str(bag), "-b", "1024") as recorder,
    ):
        assert await pub.wait_for_subscribers(1, timeout=WAIT)
        # a second file starts once the first holds 1 KiB of messages: recorded for sure
        with anyio.fail_after(WAIT):
            while not (bag / "dds_bag_1.mcap").exists():
                await anyio.sleep(0.05)
        await _interrupt(recorder)
    from aiorobo.bag import read

    recorded = [msg for topic, msg, _time in read(bag) if topic == "/chatter"]
    assert len(recorded) >= 10
    first = sent.index(recorded[0])
    assert recorded == sent[first : first + len(recorded)]  # reliable: in order, none lost

    # play it back (looping) to a subscription of this process, until one full pass arrived
    async with (
        Context("dds", **dds_options()) as ctx,
        Node("dds_listener", context=ctx, parameter_services=False) as node,
    ):
        sub = node.create_subscription(String, "played", qos=100)
        async with _command(
            "bag", "play", str(bag), "--loop", "--no-progress", "--remap", "/chatter:=/played"
        ) as player:
            got: list[str] = []
            with anyio.fail_after(WAIT):
                async for msg in sub:
                    if msg.data == recorded[0].data or got:
                        got.append(msg.data)
                    if len(got) == len(recorded):
                        break
            assert got == [m.data for m in recorded]
            await _interrupt(player)


async def _json(ws: Any) -> dict[str, Any]:
    with anyio.fail_after(WAIT):
        while True:
            frame = await ws.recv()
            if isinstance(frame, str):
                return dict(json.loads(frame))


async def test_foxglove_bridge_serves_a_dds_topic_to_a_websocket_client() -> None:
    from websockets.asyncio.client import connect

    async with _talker() as (_node, _pub, sent), _command("foxglove", "--port", "0") as bridge:
        assert bridge.stderr is not None
        line = b""
        with anyio.fail_after(WAIT):
            while b"\n" not in line:
                line += await bridge.stderr.receive()
        found = re.search(rb"ws://127\.0\.0\.1:(\d+)", line)
        assert found, line
        url = f"ws://127.0.0.1:{found.group(1).decode()}"
        async with connect(url, subprotocols=["foxglove.websocket.v1"]) as ws:  # type: ignore[list-item]
            assert (await _json(ws))["op"] == "serverInfo"
            channel: dict[str, Any] = {}
            while not channel:  # the bridge advertises /chatter once it discovered it
                news = await _json(ws)
                if news["op"] == "advertise":
                    channel = next((c for c in news["channels"] if c["topic"] == "/chatter"), {})
            assert channel["encoding"] == "cdr"
            assert channel["schemaName"] == "std_msgs/msg/String"
            assert channel["schema"] == aiorobo.message_definition(String)
            subscribe = {"id": 3, "channelId": channel["id"]}
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [subscribe]}))
            with anyio.fail_after(WAIT):
                while not isinstance(frame := await ws.recv(), bytes):
                    pass
        opcode, sid, stamp = struct.unpack_from("<BIQ", frame)
        assert (opcode, sid) == (1, 3) and stamp > 0
        payload = frame[13:]
        decoded = aiorobo.deserialize(payload, String)
        reference = aiorobo.serialize(sent[sent.index(decoded)])
        # the CDR bytes sent, as DDS carries them: padded to a multiple of 4 bytes
        assert payload[: len(reference)] == reference and len(payload) % 4 == 0
        assert payload[len(reference) :] == bytes(len(payload) - len(reference))
        await _interrupt(bridge)
