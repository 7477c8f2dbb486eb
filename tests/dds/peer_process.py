"""Building the C and C++ DDS peers once per session and running them as line-printing
processes (loopback-only configuration in their environment)."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import AsyncIterator, Sequence
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

import anyio
import anyio.abc
import pytest

from tests.dds.dds_helpers import loopback_config

PEERS = Path(__file__).parent / "peers"


def _cache_dir(tag: str, sources: Sequence[Path]) -> Path:
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / f"aiorobo-dds-peer-{tag}-{digest}"


def build_cyclone_peer() -> Path:
    """The C peer on Debian's Cyclone DDS (``cyclonedds-dev``), compiled once per source."""
    sources = [PEERS / "cyclone_peer.c", PEERS / "ros_types.idl"]
    out = _cache_dir("cyclone", sources)
    binary = out / "cyclone_peer"
    if binary.exists():
        return binary
    missing = [tool for tool in ("idlc", "cc") if shutil.which(tool) is None]
    if missing or not Path("/usr/include/dds/dds.h").exists():
        pytest.skip(f"the Cyclone DDS C peer needs cyclonedds-dev and idlc (missing: {missing})")
    work = Path(tempfile.mkdtemp(prefix="aiorobo-dds-build-"))
    try:
        subprocess.run(["idlc", "-x", "final", str(PEERS / "ros_types.idl")], cwd=work,
                       check=True, capture_output=True, timeout=60)  # fmt: skip
        subprocess.run(
            ["cc", "-O1", "-o", "cyclone_peer", "-I.", str(PEERS / "cyclone_peer.c"),
             "ros_types.c", "-lddsc"],
            cwd=work, check=True, capture_output=True, timeout=120,
        )  # fmt: skip
        out.mkdir(parents=True, exist_ok=True)
        shutil.move(str(work / "cyclone_peer"), binary)
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"building the Cyclone peer failed: {exc.stderr.decode(errors='replace')}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return binary


class Peer:
    """A running peer: read its output line by line, kill it."""

    def __init__(self, process: anyio.abc.Process) -> None:
        self.process = process
        self._buffer = b""
        self.lines: list[str] = []

    async def line(self, timeout: float = 10.0) -> str:
        """The next line the peer prints (TimeoutError when none comes in time)."""
        assert self.process.stdout is not None
        with anyio.fail_after(timeout):
            while b"\n" not in self._buffer:
                self._buffer += await self.process.stdout.receive()
        line, _, self._buffer = self._buffer.partition(b"\n")
        text = line.decode()
        self.lines.append(text)
        return text

    async def expect(self, prefix: str, timeout: float = 10.0) -> str:
        """Read lines until one starts with ``prefix``."""
        with anyio.fail_after(timeout):
            while True:
                text = await self.line(timeout)
                if text.startswith(prefix):
                    return text

    def kill(self) -> None:
        """kill -9."""
        if self.process.returncode is None:
            self.process.kill()


@asynccontextmanager
async def run_peer(
    command: Sequence[str], *, lease: float | None = None, env: dict[str, str] | None = None
) -> AsyncIterator[Peer]:
    """Run ``command`` with the loopback-only Cyclone configuration; killed on exit."""
    environment = dict(os.environ, CYCLONEDDS_URI=loopback_config(lease), **(env or {}))
    process = await anyio.open_process(list(command), env=environment, stderr=subprocess.DEVNULL)
    peer = Peer(process)
    try:
        yield peer
    finally:
        peer.kill()
        with anyio.move_on_after(5):
            await process.wait()
        await process.aclose()


async def talk_to_listener(
    peer: Peer, node: Any, count: int = 3, wait: float = 15.0, *, ready_seen: bool = False
) -> list[str]:
    """Once a peer listener is ready (its ``ready`` line read here, or already by the caller
    with ``ready_seen``) and matched, publish ``aiorobo says N`` (N < ``count``) on /chatter
    from ``node``; the lines the peer printed for them (it exits after the last one)."""
    from interfaces.std_msgs.msg import String

    if not ready_seen:
        await peer.expect("ready", timeout=wait)
    pub = node.create_publisher(String, "chatter", qos=10)
    assert await pub.wait_for_subscribers(1, timeout=wait)
    for n in range(count):
        await pub.publish(String(data=f"aiorobo says {n}"))
    return [await peer.line(wait) for _ in range(count)]


def fast_profile(directory: Path) -> Path:
    """A Fast DDS profile ``loopback``: UDPv4 on 127.0.0.1 only (interface whitelist, no
    shared memory, no multicast locators), initial peers 127.0.0.1."""
    local = "<locator><udpv4><address>127.0.0.1</address></udpv4></locator>"
    xml = f"""<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="loopback">
    <rtps>
      <userTransports><transport_id>udp_loopback</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <metatrafficUnicastLocatorList>{local}</metatrafficUnicastLocatorList>
        <initialPeersList>{local}</initialPeersList>
      </builtin>
      <defaultUnicastLocatorList>{local}</defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
"""
    path = directory / "fastdds_loopback.xml"
    path.write_text(xml)
    return path


def build_fast_peer() -> Path:
    """The C++ peer on Debian's Fast DDS (``libfastrtps-dev`` + ``fastddsgen``), built once."""
    sources = [PEERS / "fast_peer.cpp", PEERS / "fast_types.idl"]
    out = _cache_dir("fast", sources)
    binary = out / "fast_peer"
    if binary.exists():
        return binary
    missing = [tool for tool in ("fastddsgen", "c++") if shutil.which(tool) is None]
    if missing or not Path("/usr/include/fastdds").exists():
        pytest.skip(
            f"the Fast DDS C++ peer needs libfastrtps-dev and fastddsgen (missing: {missing})"
        )
    work = Path(tempfile.mkdtemp(prefix="aiorobo-dds-build-"))
    try:
        shutil.copy(PEERS / "fast_types.idl", work)
        subprocess.run(["fastddsgen", "-replace", "fast_types.idl"], cwd=work, check=True,
                       capture_output=True, timeout=120)  # fmt: skip
        subprocess.run(
            ["c++", "-O1", "-std=c++11", "-o", "fast_peer", "-I.", str(PEERS / "fast_peer.cpp"),
             "fast_types.cxx", "fast_typesPubSubTypes.cxx", "-lfastrtps", "-lfastcdr"],
            cwd=work, check=True, capture_output=True, timeout=300,
        )  # fmt: skip
        out.mkdir(parents=True, exist_ok=True)
        shutil.move(str(work / "fast_peer"), binary)
        fast_profile(out)
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"building the Fast DDS peer failed: {exc.stderr.decode(errors='replace')}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return binary
