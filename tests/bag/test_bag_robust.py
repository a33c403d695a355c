"""Damaged, truncated, unindexed and foreign files: clean one-line errors and maximal recovery."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from bag_helpers import write_small_bag

from hrc_bridge.bag import BagError, Reader
from hrc_bridge.bag.cli import main as bag_main
from hrc_bridge.bag.reindex import reindex

ROOT = Path(__file__).resolve().parents[2]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "hrc_bridge", "bag", *args], capture_output=True, text=True, timeout=60
    )


def all_messages(path: Path, recover: bool = False) -> list[tuple[str, int, bytes]]:
    with Reader(path, recover=recover) as r:
        return [(c.topic, t, d) for c, t, d in r.messages()]


def assert_one_line(stderr: str, *needles: str) -> None:
    lines = stderr.strip().splitlines()
    assert len(lines) >= 1 and "Traceback" not in stderr, stderr
    for needle in needles:
        assert needle in lines[0], (needle, stderr)


@pytest.mark.parametrize(
    "content, problem",
    [
        (b"", "file is empty"),
        (b"hello, I am a text file\n" * 10, "not a bag file"),
        (b"#ROSBAG V1.2\n" + bytes(200), "format 1.2 is not supported"),
        (b"#ROSBAG V2.0\n" + b"\xff\xff\xff\x7f" + bytes(100), "bag header is damaged"),
    ],
)
def test_bag_non_bag_files_give_one_line_errors(tmp_path, content, problem):
    path = tmp_path / "x.bag"
    path.write_bytes(content)
    with pytest.raises(BagError, match=problem) as err:
        Reader(path).open()
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)
    result = run_cli("info", str(path))
    assert result.returncode == 1
    assert_one_line(result.stderr, str(path))


def test_bag_missing_file_and_directory(tmp_path):
    for path, problem in ((tmp_path / "nope.bag", "no such file"), (tmp_path, "is a directory")):
        with pytest.raises(BagError, match=problem):
            Reader(path).open()


def test_bag_truncated_bag_info_reports_what_can_be_read(tmp_path):
    path = write_small_bag(tmp_path / "t.bag", "none", n=60)
    full = all_messages(path)
    data = path.read_bytes()
    with Reader(path) as r:
        third = r.chunks[len(r.chunks) // 2].pos
    path.write_bytes(data[: third + 200])  # cut inside a chunk in the middle: the index is gone too
    with pytest.raises(BagError, match=r"unindexed|index"):
        Reader(path).open()
    got = all_messages(path, recover=True)
    assert got and got == full[: len(got)]  # a prefix, intact
    result = run_cli("info", str(path))
    assert result.returncode == 1 and "messages:" in result.stdout
    assert all(line.startswith(f"hrc-bridge bag info: {path}:") for line in result.stderr.splitlines())
    # reindex keeps every complete chunk and the complete messages of the cut (uncompressed) one
    out, n, _ = reindex(path, tmp_path / "fixed.bag")
    assert n == len(got) and all_messages(out) == got


def test_bag_corrupt_chunk_is_named_and_skipped(tmp_path):
    path = write_small_bag(tmp_path / "c.bag", "lz4", n=80)
    full = all_messages(path)
    with Reader(path) as r:
        victim = r.chunks[2]
        lost = sum(victim.counts.values())
        n_chunks = len(r.chunks)
    data = bytearray(path.read_bytes())
    mid = victim.data_pos + victim.data_len // 2
    data[mid : mid + 8] = b"\xde\xad\xbe\xef" * 2
    path.write_bytes(bytes(data))
    with pytest.raises(BagError, match=f"chunk at offset {victim.pos}") as err:
        all_messages(path)
    assert "\n" not in str(err.value)
    with Reader(path, recover=True) as r:
        got = [(c.topic, t, d) for c, t, d in r.messages()]
        assert any(f"chunk at offset {victim.pos}" in p for p in r.problems)
    assert len(got) == len(full) - lost
    out, n, problems = reindex(path, tmp_path / "fixed.bag")
    assert n == len(full) - lost and any("skipped" in p for p in problems)
    with Reader(out) as r:
        assert r.message_count == n and n_chunks > 3
    assert bag_main(["info", str(path)]) == 0  # the index is intact: info itself is fine


def test_bag_unindexed_active_bag_reindexes(tmp_path):
    """A writer killed mid-recording (os._exit after flushing chunks) leaves an unindexed .active."""
    active = tmp_path / "rec.bag.active"
    code = f"""
import os, sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
from hrc_bridge.bag import Writer
from bag_helpers import string_bytes
w = Writer({str(active)!r}, chunk_threshold=500); w.open()
c = w.add_connection("/chatter", "std_msgs/String", callerid="/talker")
for i in range(200):
    w.write(c, 10**9 + i, string_bytes("m%d" % i))
os._exit(0)
"""
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
    with pytest.raises(BagError, match="unindexed"):
        Reader(active).open()
    assert run_cli("reindex", str(active)).returncode == 0
    fixed = tmp_path / "rec.bag"
    msgs = all_messages(fixed)
    # everything but the chunk being filled (under 500 bytes: at most a few messages) survives
    assert 190 <= len(msgs) < 200
    assert [d for _, _, d in msgs] == [string_bytes_(f"m{i}") for i in range(len(msgs))]


def string_bytes_(text: str) -> bytes:
    from bag_helpers import string_bytes

    return string_bytes(text)


def test_bag_fuzz_reader_clean_errors_only(tmp_path):
    """1,200 byte-flip / truncation / length cases of real bags, under a 2 GiB address-space cap."""
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "bench" / "fuzz_bag.py"),
            "--cases",
            "1200",
            "--quick",
            "--seed",
            str(os.getpid() % 1000),
            "--memory-limit",
            "2048",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert " 0 failures" in result.stdout
