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
