"""rosbag's record and play flags as scripts use them, over real processes on a private graph:
record ``--size`` (alone: stop there), ``--split --max-splits``, ``--node``, ``-p``; play
``--prefix``, ``--wait-for-subscribers``, ``--skip-empty`` and the status line's ``/ <length>``
(beside Debian's C++ ``rosbag play``)."""

from __future__ import annotations

import os
import pty
import re
import select
import subprocess
import sys
import time
from pathlib import Path

import oracle
from bag_helpers import string_bytes, write_small_bag
from test_bag_graph import messages, source_bag, stop

from hrc_bridge.bag import Reader, Writer

BIG = 100_000  # bytes of each /big message

PUBLISHER = r"""
import os, sys
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
rospy.init_node("source")
state = rospy.Publisher("/state", ArmState, latch=True, queue_size=1)
state.publish(ArmState(state="WORKING", action="get", object="latched"))  # before any recorder
big = rospy.Publisher("/big", String, queue_size=1000)
chatter = rospy.Publisher("/chatter", String, queue_size=100)
print("latched", flush=True)
subs = int(sys.argv[1])
while big.get_num_connections() < subs or chatter.get_num_connections() < 4:
    rospy.sleep(0.05)
while not os.path.exists(sys.argv[2]):  # the test's go
    rospy.sleep(0.05)
rospy.sleep(0.5)
for i in range(20):
    chatter.publish(String(data=f"chat {i}"))
for i in range(300):
    big.publish(String(data=("%06d" % i) + "x" * (BIG - 6)))
    rospy.sleep(0.004)
print("done", flush=True)
rospy.spin()
""".replace("BIG", str(BIG))

LISTENER = r"""
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("listener")
rospy.Subscriber("/chatter", String, lambda m: None)
print("ready", flush=True)
rospy.spin()
"""


def test_bag_record_size_max_splits_node_and_publish(graph, tmp_path):
    # /big has two recorders (size, ring)
    source = graph.graph.python(PUBLISHER, name="source", args=["2", str(tmp_path / "go")])
    source.wait_output("latched", 30)
    listener = graph.python(LISTENER)
    listener.wait_output("ready", 30)
    recs = {
        "size": graph.bag("record", "-a", "--size", "10", "-O", "size", "-x", "/rosout.*"),
        "ring": graph.bag("record", "--split", "--size", "2", "--max-splits", "2", "-O", "ring", "/big"),
        "node": graph.bag("record", "--node", "/listener", "-O", "node"),
        "pub": graph.bag("record", "-p", "-O", "pub", "/chatter", "/state"),
    }
    for proc in recs.values():
        proc.wait_output("Recording to", timeout=30, stream="stderr")
    begin = graph.bag("record", "-l", "1", "-O", "begin", "/begin_write")  # latched: a late joiner has it
    assert begin.wait(timeout=30) == 0, begin.stderr()
    (tmp_path / "go").touch()
    source.wait_output("done", 90)
    # --size without --split: the recorder stopped by itself at 10 MB (rosbag's "maximum size")
    assert recs["size"].wait(timeout=60) == 0, recs["size"].stderr()
    size = (tmp_path / "size.bag").stat().st_size
    assert 10 << 20 < size < (10 << 20) + 4 * BIG, size
    got, _ = messages(tmp_path / "size.bag")
    bigs = [bytes(d) for topic, *_, d in got if topic == "/big"]
    assert 90 < len(bigs) < 300 and bigs == sorted(bigs)  # the first ones, in order, then stop
    time.sleep(1.0)
    for name in ("ring", "node", "pub"):
        stop(recs[name])
    # --split --max-splits 2: only the two newest closed files and the last one remain
    parts = sorted(tmp_path.glob("ring_*.bag"), key=lambda p: int(p.stem.split("_")[1]))
    indices = [int(p.stem.split("_")[1]) for p in parts]
    assert len(parts) == 3 and indices[0] >= 10, indices
    assert indices == list(range(indices[0], indices[0] + 3)), indices
    last = [bytes(m[4]) for p in parts for m in messages(p)[0]]
    assert last[-1][4:10] == b"000299"  # the newest messages are kept
    # --node /listener: what that node subscribes to, nothing else
    node_topics = messages(tmp_path / "node.bag")[1]
    assert set(node_topics) == {"/chatter"} and node_topics["/chatter"].count == 20
    # -p: the file name on /begin_write (std_msgs/String, latched); the recorder joined late and
    # still has the latched /state from before it started
    (name,) = [bytes(d) for *_, d in messages(tmp_path / "begin.bag")[0]]
    assert name == string_bytes("pub.bag")
    with Reader(tmp_path / "begin.bag") as r:
        conn = r.topics["/begin_write"].connections[0]
        assert conn.type == "std_msgs/String" and conn.latching
    pub_topics = messages(tmp_path / "pub.bag")[1]
    assert pub_topics["/state"].count == 1 and pub_topics["/chatter"].count == 20


ECHO = r"""
import sys
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("echo", anonymous=True)
got = []
rospy.Subscriber(sys.argv[1], String, lambda m: got.append(m.data))
print("ready", flush=True)
n = int(sys.argv[2])
while len(got) < n and not rospy.is_shutdown():
    rospy.sleep(0.01)
print("\n".join(got), flush=True)
"""


def gap_bag(path: Path, gap_s: int = 30) -> Path:
    with Writer(path) as w:
        conn = w.add_connection("/chatter", "std_msgs/String", callerid="/talker")
        t = 10**9 * 1000
        for i, stamp in enumerate((t, t + 10**8, t + gap_s * 10**9, t + gap_s * 10**9 + 10**8)):
            w.write(conn, stamp, string_bytes(f"hello {i}"))
    return path


def test_bag_play_prefix_wait_for_subscribers_and_skip_empty(graph, tmp_path):
    src = source_bag(tmp_path / "src.bag", n=40)
    gap = gap_bag(tmp_path / "gap.bag")
    # --wait-for-subscribers: nothing is published before the subscriber comes; it gets everything
    waiting = graph.bag("play", "-q", "-d", "0", "--wait-for-subscribers", str(src), "--topics", "/chatter")
    time.sleep(3.0)
    assert waiting.returncode is None, waiting.stderr()  # still waiting
    late = graph.graph.python(ECHO, name="late", args=["/chatter", "10"])
    assert waiting.wait(timeout=60) == 0, waiting.stderr()
    assert late.wait(timeout=30) == 0, late.stderr()
    assert late.stdout().split("\n")[1:-1] == [f"hello {i}" for i in range(0, 40, 4)]
    # -p/--prefix: every topic under /pre
    pre = graph.graph.python(ECHO, name="pre", args=["/pre/chatter", "10"])
    pre.wait_output("ready", 30)
    play = graph.bag("play", "-q", "-d", "1.5", "-p", "/pre", str(src))
    assert play.wait(timeout=60) == 0, play.stderr()
    assert pre.wait(timeout=30) == 0, pre.stderr()
    assert pre.stdout().split("\n")[1:-1] == [f"hello {i}" for i in range(0, 40, 4)]
    # --skip-empty 1: the 30 s without messages is skipped, and nothing is lost
    skipper = graph.graph.python(ECHO, name="skipper", args=["/chatter", "4"])
    skipper.wait_output("ready", 30)
    t0 = time.monotonic()
    play = graph.bag("play", "-q", "-d", "1.5", "--skip-empty", "1", str(gap))
    assert play.wait(timeout=60) == 0, play.stderr()
    assert time.monotonic() - t0 < 20  # 30 s of bag time otherwise
    assert skipper.wait(timeout=30) == 0, skipper.stderr()
    assert skipper.stdout().split("\n")[1:-1] == [f"hello {i}" for i in range(4)]


STATUS = re.compile(r" \[RUNNING\]  Bag Time: +(\d+\.\d{6})   Duration: (\d+\.\d{6}) / (\d+\.\d{6}) {15}\r")


def _status_lines(argv: list[str], env: dict[str, str], cwd: Path, timeout: float = 60) -> str:
    """stdout of ``argv`` run on a pseudo-terminal (the status line is for terminals)."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(argv, env=env, cwd=cwd, stdin=slave, stdout=slave, stderr=subprocess.DEVNULL)
    os.close(slave)
    out = b""
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            if select.select([master], [], [], 0.2)[0]:
                try:
                    chunk = os.read(master, 65536)
                except OSError:
                    break
                if not chunk:
                    break
                out += chunk
            elif proc.poll() is not None:
                break
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(10)
        os.close(master)
    return out.decode(errors="replace")


COUNT = r"""
import sys, time
from hrc_bridge import rospy
from hrc_bridge.transport.topics import RawSubscriber
rospy.init_node("count", anonymous=True)
n, last = [0], [time.monotonic()]
def cb(data, info):
    n[0] += 1
    last[0] = time.monotonic()
RawSubscriber(sys.argv[1], cb, queue_size=None)
print("ready", flush=True)
while n[0] < int(sys.argv[2]) and time.monotonic() - last[0] < 60:
    time.sleep(0.01)
print(n[0], flush=True)
"""


def test_bag_play_immediate_delivers_everything_before_exiting(graph, tmp_path):
    """The player's exit does not drop what is still queued for a subscriber (the end of a fast play)."""
    n = 20_000
    with Writer(tmp_path / "many.bag") as w:
        conn = w.add_connection("/many", "std_msgs/Int32", callerid="/bench")
        for i in range(n):
            w.write(conn, 10**12 + i * 10**6, i.to_bytes(4, "little"))
    count = graph.graph.python(COUNT, name="count", args=["/many", str(n)])
    count.wait_output("ready", 30)
    many = str(tmp_path / "many.bag")
    play = graph.bag("play", "-q", "--immediate", "--wait-for-subscribers", "-d", "0", many)
    assert play.wait(timeout=120) == 0, play.stderr()
    assert count.wait(timeout=90) == 0, count.stderr()
    assert count.stdout().split() == ["ready", str(n)]


def test_bag_play_status_line_shows_the_length(graph, tmp_path):
    src = source_bag(tmp_path / "src.bag", n=100)  # 0.495 s of bag time
    ours = _status_lines([sys.executable, "-m", "hrc_bridge", "bag", "play", "-d", "0", str(src)],
                         graph.graph.env, tmp_path)
    rows = STATUS.findall(ours)
    assert rows, ours
    assert {length for *_, length in rows} == {"0.495000"}
    assert float(rows[-1][1]) <= 0.495 and float(rows[0][0]) >= 1000.0
    if oracle.ROS1:  # Debian's C++ player prints the same line for the same bag
        with oracle.roscore(tmp_path) as env:
            theirs = _status_lines(["/usr/bin/rosbag", "play", str(src)], env, tmp_path)
        real = STATUS.findall(theirs)
        assert real and {length for *_, length in real} == {"0.495000"}, theirs


def test_bag_help_is_true_about_compression_and_left_out_verbs(tmp_path):
    """``bag --help`` says bz2 is compress's default, as rosbag, and it is; it names what is left out."""
    hrc = [sys.executable, "-m", "hrc_bridge"]
    usage = subprocess.run([*hrc, "bag", "--help"], capture_output=True, text=True, timeout=60)
    assert usage.returncode == 0 and "compress bags (bz2 by default, or --lz4)" in usage.stdout
    assert "Left out on purpose: rosbag's fix" in usage.stdout and "encrypt/decrypt" in usage.stdout
    bag = write_small_bag(tmp_path / "c.bag")
    done = subprocess.run([*hrc, "bag", "compress", str(bag)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    with Reader(bag) as r:
        assert {c.compression for c in r.chunks} == {"bz2"}
