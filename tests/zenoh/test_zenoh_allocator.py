"""glibc's malloc tuned for large samples: freed megabytes stay warm for the next ones.

Each check runs in a fresh interpreter (the tuning is process-wide, once per process).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from aiorobo.transport.zenoh._allocator import OPT_OUT
from tests.zenoh.zenoh_helpers import zenoh_options

MB = 1 << 20
BURSTS = 20
#: each burst writes 4 MB of fresh 1 MB buffers, then frees them
PAGES = BURSTS * 4 * MB // os.sysconf("SC_PAGE_SIZE")
PROBE = f"""
import json, resource
from aiorobo.transport.zenoh._allocator import keep_large_buffers
tuned = keep_large_buffers()
again = keep_large_buffers()

def faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt

def burst():
    blocks = [b"x" * {MB} for _ in range(4)]  # written page by page, as a sample's copy is
    del blocks

burst()
before = faults()
for _ in range({BURSTS}):
    burst()
print(json.dumps({{"tuned": tuned, "again": again, "faults": faults() - before}}))
"""

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux") or not os.confstr("CS_GNU_LIBC_VERSION"),
    reason="the tuning applies to glibc only",
)


SAMPLES = """
import json, sys, anyio
from aiorobo import Context, Node
from aiorobo.transport.zenoh import _allocator
from interfaces.std_msgs.msg import UInt8MultiArray

async def main():
    async with Context("zenoh", **json.loads(sys.argv[1])) as ctx, Node("n", context=ctx) as node:
        pub = node.create_publisher(UInt8MultiArray, "blob", qos=10)
        sub = node.create_subscription(UInt8MultiArray, "blob", qos=10)
        assert await pub.wait_for_subscribers(1, timeout=20)
        seen = []
        for size in (1000, 300_000):  # a small sample, then a large one
            await pub.publish(UInt8MultiArray(data=bytes(size)))
            with anyio.fail_after(20):
                got = await sub.receive()
            seen.append([len(got.data), list(_allocator._done)])
        print(json.dumps(seen))

anyio.run(main)
"""


def _probe(**env: str) -> dict[str, object]:
    environ = {k: v for k, v in os.environ.items() if not k.startswith(("MALLOC_", "GLIBC_"))}
    environ.pop(OPT_OUT, None)
    result = subprocess.run(
        [sys.executable, "-c", PROBE],
        capture_output=True,
        text=True,
        timeout=60,
        env={**environ, **env},
    )
    assert result.returncode == 0, result.stderr
    return dict(json.loads(result.stdout))


def test_tuned_process_reuses_freed_megabytes_without_page_faults() -> None:
    probe = _probe()
    assert probe["tuned"] is True and probe["again"] is True
    assert int(str(probe["faults"])) < PAGES // 10  # fresh pages would fault on every one


@pytest.mark.parametrize(
    "env", [{OPT_OUT: "0"}, {"GLIBC_TUNABLES": "glibc.malloc.perturb=0"}], ids=["opt-out", "user"]
)
def test_the_users_choice_is_left_alone(env: dict[str, str]) -> None:
    probe = _probe(**env)
    assert probe["tuned"] is False and probe["again"] is False


def test_the_first_large_sample_tunes_the_process(router: str) -> None:
    environ = {k: v for k, v in os.environ.items() if not k.startswith(("MALLOC_", "GLIBC_"))}
    environ.pop(OPT_OUT, None)
    result = subprocess.run(
        [sys.executable, "-c", SAMPLES, json.dumps(zenoh_options(router))],
        capture_output=True,
        text=True,
        timeout=60,
        env=environ,
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == [[1000, []], [300_000, [True]]]
