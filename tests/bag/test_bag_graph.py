"""``bag play`` and ``bag record`` over the real transport: separate processes on a private graph."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest
from bag_helpers import overloaded, string_bytes

from hrc_bridge.bag import Reader, Writer
from hrc_bridge.msg import get_message_class, register_definition, serialize

OUTER = "int32 a\nstring name\nfoo_pkg/Inner inner\n" + "=" * 80 + "\nMSG: foo_pkg/Inner\nfloat64 x\n"


def source_bag(path: Path, n: int = 60) -> Path:
    """Four topics, one message every 5 ms in turn; a latched one; a type we do not ship."""
    outer = register_definition("foo_pkg/Outer", OUTER)
    arm = get_message_class("human_robot_collaboration_msgs/ArmState")
    with Writer(path, compression="lz4", chunk_threshold=2000) as w:
        chat = w.add_connection("/chatter", "std_msgs/String", callerid="/talker")
        num = w.add_connection("/num", "std_msgs/Int32", callerid="/counter")
        state = w.add_connection(
            "/state", "human_robot_collaboration_msgs/ArmState", callerid="/ap", latching=True
        )
        foo = w.add_connection("/foo", "foo_pkg/Outer", md5sum=outer._md5sum, definition=OUTER, callerid="/f")
        t = 10**9 * 1000
        for i in range(n):
            kind = i % 4
            if kind == 0:
                w.write(chat, t, string_bytes(f"hello {i}"))
            elif kind == 1:
                w.write(num, t, i.to_bytes(4, "little"))
            elif kind == 2:
                w.write(state, t, serialize(arm(state="WORKING", action="get", object=str(i))))
            else:
                m = outer()
                m.a, m.name, m.inner.x = i, f"n{i}", i / 4
                w.write(foo, t, serialize(m))
            t += 5_000_000
    return path


def messages(path: Path):
    with Reader(path) as r:
        return [(c.topic, c.type, c.md5sum, t, d) for c, t, d in r.messages()], r.topics


def _key(m):
    return m[:3] + m[4:]  # topic, type, md5, bytes


def assert_same_messages(got, sent) -> None:
    """Same messages, each topic in the same order (across topics, receipt threads may interleave)."""
    for topic in {m[0] for m in sent}:
        assert [_key(m) for m in got if m[0] == topic] == [_key(m) for m in sent if m[0] == topic], topic
    assert sorted(map(_key, got)) == sorted(map(_key, sent))


def stop(proc, sig=signal.SIGINT, timeout=20.0) -> int:
    """Signal a recorder like Ctrl-C; its exit code (0), with its stderr when it is not."""
    proc.popen.send_signal(sig)
    code = proc.wait(timeout=timeout)
    assert code == 0, f"{proc.name} exited {code}: {proc.stderr()[-3000:]}"
    return code


def _round_trip(graph, tmp_path):
    src = source_bag(tmp_path / "src.bag")
    rec = graph.bag("record", "-O", "out", "/chatter", "/num", "/state", "/foo")
    rec.wait_output("Recording to", timeout=30, stream="stderr")
    play = graph.bag("play", "-q", "-d", "1.0", str(src))
    assert play.wait(timeout=60) == 0, play.stderr()
    time.sleep(0.5)
    stop(rec)
    assert not (tmp_path / "out.bag.active").exists()
    return messages(src), messages(tmp_path / "out.bag")


def test_bag_record_of_play_gives_the_same_messages(graph, tmp_path):
    (sent, sent_topics), (got, got_topics) = _round_trip(graph, tmp_path)
    assert_same_messages(got, sent)
    for topic, info in got_topics.items():
        conn, original = info.connections[0], sent_topics[topic].connections[0]
        assert conn.definition == original.definition  # the publisher's definition, also for foo_pkg
        assert conn.latching == original.latching
        assert list(conn.header) == ["callerid", "latching", "md5sum", "message_definition", "topic", "type"]


def test_bag_record_of_play_keeps_the_timing(graph, tmp_path):
    if reason := overloaded():
        pytest.skip(reason)
    (sent, _), (got, _) = _round_trip(graph, tmp_path)
    # times at rate 1: within 5 ms of the bag's schedule, up to the constant transport delay (the
    # median), matched per message, not per position
    when = {m[4]: m[3] for m in got}
    delays = sorted((when[m[4]] - m[3]) / 1e6 for m in sent)
    median = delays[len(delays) // 2]
    offsets = [abs((when[m[4]] - m[3]) / 1e6 - median) for m in sent]
    assert sum(o <= 5.0 for o in offsets) / len(offsets) >= 0.9, offsets
    if max(offsets) <= 5.0:  # no stall: then the order is global too
        assert list(map(_key, got)) == list(map(_key, sent))


def test_bag_record_sigkill_leaves_a_recoverable_active_bag(graph, tmp_path):
    src = source_bag(tmp_path / "src.bag", n=120)
    rec = graph.bag("record", "-O", "killed", "-a")
    rec.wait_output("Recording to", timeout=30, stream="stderr")
    play = graph.bag("play", "-q", "-d", "1.5", str(src))
    assert play.wait(timeout=60) == 0
    time.sleep(2.5)  # longer than the recorder's chunk flush interval (1 s busy, 0.2 s idle)
    rec.kill()  # SIGKILL
    active = tmp_path / "killed.bag.active"
    assert active.exists() and not (tmp_path / "killed.bag").exists()
    fix = graph.bag("reindex", str(active))
    assert fix.wait(timeout=60) == 0, fix.stderr()
    got, _ = messages(tmp_path / "killed.bag")
    sent, _ = messages(src)
    mine = [m for m in got if m[0] in ("/chatter", "/num", "/state", "/foo")]
    assert_same_messages(mine, sent)  # nothing lost: the recorder flushed its chunks before the kill


def test_bag_record_selection_split_and_limit(graph, tmp_path):
    src = source_bag(tmp_path / "src.bag", n=200)  # 1 s of messages
    recs = {
        "regex": graph.bag("record", "-O", "regex", "-e", "/(chatter|num)"),
        "exclude": graph.bag("record", "-O", "exclude", "-a", "-x", "/foo|/rosout.*|.*/request|.*/response"),
        "limit": graph.bag("record", "-O", "limit", "-l", "7", "/chatter", "/num"),
        "split": graph.bag("record", "-O", "split", "--split", "--duration", "0.4", "--lz4", "/chatter"),
    }
    for proc in recs.values():
        proc.wait_output("Recording to", timeout=30, stream="stderr")
    play = graph.bag("play", "-q", "-d", "1.5", str(src))
    assert play.wait(timeout=60) == 0
    time.sleep(0.5)
    assert recs["limit"].wait(timeout=20) == 0  # stops by itself once every topic has its 7
    for name in ("regex", "exclude", "split"):
        assert stop(recs[name]) == 0, name
    assert set(messages(tmp_path / "regex.bag")[1]) == {"/chatter", "/num"}
    assert set(messages(tmp_path / "exclude.bag")[1]) == {"/chatter", "/num", "/state"}
    limit_topics = messages(tmp_path / "limit.bag")[1]
    assert {t: i.count for t, i in limit_topics.items()} == {"/chatter": 7, "/num": 7}
    parts = sorted(tmp_path.glob("split_*.bag"))
    assert len(parts) >= 2
    chatter = [m[4] for p in parts for m in messages(p)[0]]
    assert chatter == [string_bytes(f"hello {i}") for i in range(0, 200, 4)]
    with Reader(parts[0]) as r:
        assert {c.compression for c in r.chunks} == {"lz4"}


SERVICE = r"""
import sys
from hrc_bridge import rospy
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
rospy.init_node("server")
rospy.Service("/action_provider/service_left", DoAction,
              lambda req: DoActionResponse(success=True, response="done " + req.action))
print("ready", flush=True)
rospy.spin()
"""

CLIENT = r"""
from hrc_bridge import rospy
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction
rospy.init_node("client", anonymous=True)
rospy.wait_for_service("/action_provider/service_left", timeout=20)
call = rospy.ServiceProxy("/action_provider/service_left", DoAction)
for action in ("get", "pass", "home"):
    assert call(action=action, objects=[1]).success
    rospy.sleep(0.2)
"""


def test_bag_record_all_records_service_calls(graph, tmp_path):
    server = graph.python(SERVICE)
    server.wait_output("ready", timeout=30)
    rec = graph.bag("record", "-O", "calls", "-a")
    rec.wait_output("Recording to", timeout=30, stream="stderr")
    time.sleep(1.5)  # the recorder discovers the mirror topics and subscribes
    client = graph.python(CLIENT)
    assert client.wait(timeout=60) == 0, client.stderr()
    time.sleep(0.5)
    assert stop(rec) == 0
    from hrc_bridge.bag import Bag

    with Bag(tmp_path / "calls.bag") as bag:
        req = [m for _, m, _ in bag.read_messages(topics="/action_provider/service_left/request")]
        resp = [m for _, m, _ in bag.read_messages(topics="/action_provider/service_left/response")]
    assert [r.action for r in req] == ["get", "pass", "home"]
    assert [r.response for r in resp] == ["done get", "done pass", "done home"]
    assert req[0]._type == "human_robot_collaboration_msgs/DoActionRequest"


def test_bag_record_duration_and_prefix(graph, tmp_path):
    rec = graph.bag("record", "-o", "pre", "--duration", "1", "--bz2", "/nobody")
    assert rec.wait(timeout=60) == 0, rec.stderr()  # stops by itself
    (bag,) = tmp_path.glob("pre_*.bag")
    with Reader(bag) as r:
        assert r.message_count == 0


def test_bag_play_and_record_errors(graph, tmp_path):
    (tmp_path / "junk.bag").write_bytes(b"not a bag")
    play = graph.bag("play", str(tmp_path / "junk.bag"))
    assert play.wait(timeout=30) == 1
    err = play.stderr().strip().splitlines()
    assert len(err) == 1 and "not a bag file" in err[0]
    rec = graph.bag("record")
    assert rec.wait(timeout=30) == 1 and "no topics" in rec.stderr()
    rec = graph.bag("record", "--split", "/x")
    assert rec.wait(timeout=30) == 1 and "--split needs" in rec.stderr()


@pytest.mark.parametrize("flag", ["--clock"])
def test_bag_play_publishes_clock(graph, tmp_path, flag):
    src = source_bag(tmp_path / "src.bag", n=100)
    rec = graph.bag("record", "-O", "clock", "/clock")
    rec.wait_output("Recording to", timeout=30, stream="stderr")
    play = graph.bag("play", "-q", "-d", "1.0", flag, "--hz", "50", str(src))
    assert play.wait(timeout=60) == 0
    time.sleep(0.3)
    assert stop(rec) == 0
    got, topics = messages(tmp_path / "clock.bag")
    assert topics["/clock"].type == "rosgraph_msgs/Clock" and len(got) >= 10
    stamps = [int.from_bytes(d[:4], "little") * 10**9 + int.from_bytes(d[4:8], "little") for *_, d in got]
    assert stamps == sorted(stamps) and 1000 * 10**9 <= stamps[0] and stamps[-1] <= 1001 * 10**9


LATE = r"""
from hrc_bridge import rospy
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
rospy.init_node("late", anonymous=True)
print(rospy.wait_for_message("/state", ArmState, timeout=20).object, flush=True)
"""


def test_bag_play_relatches_latched_connections(graph, tmp_path):
    src = source_bag(tmp_path / "src.bag", n=12)
    play = graph.bag("play", "-k", "-d", "0.2", "--immediate", str(src))
    play.wait_output("Keeping the publishers alive", timeout=30, stream="stderr")
    late = graph.python(LATE)  # subscribes after the last /state was published
    assert late.wait(timeout=40) == 0, late.stderr()
    assert late.stdout().strip() == "10"  # the last ArmState of the bag (i = 10)
