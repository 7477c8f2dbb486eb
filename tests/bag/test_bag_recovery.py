"""Crash safety: a recorder killed with SIGKILL, truncated and corrupted files."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from aiorobo.bag import BagError, info, read, read_raw, reindex
from tests.bag.bag_helpers import record_traffic, sample_messages

pytestmark = pytest.mark.anyio

HERE = Path(__file__).parent


def test_sigkilled_recorder_loses_at_most_the_last_second(tmp_path: Path) -> None:
    out = tmp_path / "crash"
    proc = subprocess.Popen(
        [sys.executable, str(HERE / "crash_recorder.py"), str(out)],
        stdout=subprocess.PIPE,
        text=True,
    )
    published: list[tuple[int, float]] = []
    try:
        assert proc.stdout is not None
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            published.append((int(line), time.monotonic()))
            if len(published) >= 500:  # 2.5 s of data
                break
        killed_at = time.monotonic()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=5)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
    assert len(published) >= 500
    assert not (out / "metadata.yaml").exists()  # only written on a clean stop
    # info and read work directly on the unfinished bag
    summary = info(out)
    assert summary.incomplete_files == ["crash_0.mcap"]
    values = [m.data for _, m, _ in read(out)]
    safe = [n for n, at in published if at < killed_at - 1.2]
    assert len(safe) > 200
    assert values[: len(safe)] == safe  # everything older than ~1 s survived, in order
    assert summary.metadata.message_count == len(values)
    # reindex makes it whole: a summary, metadata.yaml, every recovered message
    report = reindex(out)
    assert report.rewritten == {"crash_0.mcap": len(values)}
    assert (out / "metadata.yaml").exists()
    after = info(out)
    assert after.incomplete_files == [] and after.problems == []
    assert after.metadata.message_count == len(values)
    assert [m.data for _, m, _ in read(out)] == values


async def _recorded(tmp_path: Path) -> tuple[Path, bytes, int]:
    msgs = {k: v * 20 for k, v in sample_messages().items()}
    await record_traffic(tmp_path / "bag", msgs, chunk_size=2048)
    path = tmp_path / "bag" / "bag_0.mcap"
    return path, path.read_bytes(), sum(len(v) for v in msgs.values())


def _damaged_copy(tmp_path: Path, name: str, data: bytes) -> Path:
    target = tmp_path / name
    target.mkdir()
    (target / f"{name}_0.mcap").write_bytes(data)
    return target


async def test_truncated_file_reads_what_was_written_and_reindexes(tmp_path: Path) -> None:
    _, data, total = await _recorded(tmp_path)
    cut = len(data) * 2 // 3
    bag = _damaged_copy(tmp_path, "cut", data[:cut])
    summary = info(bag)
    if not any("truncated at byte" in p for p in summary.problems):
        # the cut fell on a record boundary (records are >= 9 bytes): one byte less is inside one
        (bag / "cut_0.mcap").write_bytes(data[: cut - 1])
        summary = info(bag)
    recovered = list(read_raw(bag))
    assert 0 < len(recovered) < total
    assert any("truncated at byte" in p for p in summary.problems)
    assert "Warning: cut_0.mcap: truncated" in str(summary)
    report = reindex(bag)
    assert report.rewritten == {"cut_0.mcap": len(recovered)}
    assert [m.data for m in read_raw(bag)] == [m.data for m in recovered]


async def test_corrupted_chunk_is_skipped_and_the_rest_recovered(tmp_path: Path) -> None:
    path, data, total = await _recorded(tmp_path)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and len(summary.chunk_indexes) >= 4
    chunk = summary.chunk_indexes[len(summary.chunk_indexes) // 2]
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    garbage = bytes(b ^ 0x5A for b in data[middle : middle + 64])
    bag = _damaged_copy(tmp_path, "bad", data[:middle] + garbage + data[middle + 64 :])
    reader = read_raw(bag)
    recovered = list(reader)
    assert total // 2 < len(recovered) < total  # one or two chunks lost, the rest kept
    report = reindex(bag)
    assert report.problems and "bad_0.mcap" in report.problems[0]
    assert len(list(read_raw(bag))) == len(recovered)


async def test_not_an_mcap_file_is_a_clear_error(tmp_path: Path) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(os.urandom(100))
    with pytest.raises(BagError, match="not an MCAP file"):
        list(read(junk))
    with pytest.raises(BagError, match="no bag"):
        info(tmp_path / "nothing")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(BagError, match=r"no \.mcap files"):
        info(empty)
    shutil.rmtree(empty)
