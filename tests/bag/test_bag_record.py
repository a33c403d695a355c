"""The recorder's own logic (names, queue bound and drop count, connection headers, size split)."""

from __future__ import annotations

import re
import time
from dataclasses import dataclass

import pytest
from bag_helpers import string_bytes

from hrc_bridge.bag import BagError, Reader
from hrc_bridge.bag.record import Recorder, RecordOptions, output_base
from hrc_bridge.msg import full_text, md5sum


@dataclass(frozen=True)
class Info:
    """What the transport hands the recorder with each message (its ConnectionInfo fields)."""

    topic: str
    type: str = "std_msgs/String"
    md5sum: str = md5sum("std_msgs/String")
    definition: str = full_text("std_msgs/String")
    latched: bool = False
    callerid: str = "/talker"
    receipt_time: float = 0.0


def test_bag_record_names_like_rosbag():
    assert output_base(RecordOptions(topics=["/a"], name="session.bag")) == "session"
    assert output_base(RecordOptions(topics=["/a"], name="out")) == "out"
    assert re.fullmatch(r"run_\d{4}-\d\d-\d\d-\d\d-\d\d-\d\d", output_base(RecordOptions(prefix="run")))
    assert re.fullmatch(r"logs/\d{4}-\d\d-\d\d-\d\d-\d\d-\d\d", output_base(RecordOptions(prefix="logs/")))
    assert re.fullmatch(r"\d{4}-\d\d-\d\d-\d\d-\d\d-\d\d", output_base(RecordOptions()))
    with pytest.raises(BagError, match="no topics"):
        Recorder(RecordOptions())


def test_bag_record_bounded_queue_counts_drops():
    rec = Recorder(RecordOptions(topics=["/a"], buffer=1000, quiet=True))
    for _ in range(30):
        rec._on_message(b"x" * 100, Info("/a", receipt_time=time.time()))
    assert len(rec._queue) == 10 and rec.dropped == 20


def test_bag_record_writes_publisher_headers_and_splits_by_size(tmp_path):
    opts = RecordOptions(
        topics=["/a"], name=str(tmp_path / "s"), split=True, max_size=3000, quiet=True, chunk_size=1000
    )
    rec = Recorder(opts)
    latched = Info(
        "/state",
        "human_robot_collaboration_msgs/ArmState",
        md5sum("human_robot_collaboration_msgs/ArmState"),
        "custom definition text",
        True,
        "/ap",
    )
    for i in range(100):
        rec._write(10**9 + i, Info("/a"), string_bytes(f"message {i:04d}"))
        if i % 25 == 0:
            rec._write(10**9 + i, latched, b"\x00" * 12)
    rec._close()
    parts = sorted(tmp_path.glob("s_*.bag"), key=lambda p: int(p.stem.split("_")[1]))
    assert len(parts) >= 2 and parts == rec.files and not list(tmp_path.glob("*.active"))
    texts = []
    for part in parts:
        with Reader(part) as r:
            texts += [d for c, _, d in r.messages() if c.topic == "/a"]
            if "/state" in r.topics:
                conn = r.topics["/state"].connections[0]
                assert conn.definition == "custom definition text"  # the publisher's, verbatim
                assert conn.latching and conn.callerid == "/ap"
                assert conn.header["latching"] == b"1"
    assert texts == [string_bytes(f"message {i:04d}") for i in range(100)]


def test_bag_record_command_line_options():
    from hrc_bridge.bag.record import options_from_args

    opts, ros = options_from_args(
        [
            "-o",
            "run",
            "--bz2",
            "--chunksize",
            "2",
            "--duration",
            "1.5m",
            "-l",
            "3",
            "-b",
            "8",
            "/a",
            "/b",
            "__name:=rec",
        ]
    )
    assert (opts.prefix, opts.compression, opts.chunk_size, opts.duration, opts.limit, opts.buffer) == (
        "run",
        "bz2",
        2048,
        90.0,
        3,
        8 << 20,
    )
    assert opts.topics == ["/a", "/b"] and ros == ["__name:=rec"]
    opts, _ = options_from_args(
        ["-O", "x", "--split", "--size", "5", "--duration", "30", "--lz4", "-a", "-x", "/cam.*"]
    )
    assert (opts.name, opts.split, opts.max_size, opts.split_duration, opts.duration) == (
        "x",
        True,
        5 << 20,
        30.0,
        None,
    )
    assert opts.all and opts.exclude == "/cam.*" and opts.compression == "lz4"
    with pytest.raises(SystemExit):
        options_from_args(["-l", "0", "/a"])
    with pytest.raises(SystemExit):
        options_from_args(["--duration", "soon", "/a"])
