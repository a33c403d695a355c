"""Topics between real processes: pub/sub, latching, md5 mismatch, AnyMsg, raw bytes, bad input."""

from __future__ import annotations

import time

import pytest
from hrc_bridge.msgs.geometry_msgs.msg import PointStamped
from hrc_bridge.msgs.std_msgs.msg import Header, Int32, String

from hrc_bridge import rospy
from hrc_bridge.msg import any_msg_class, md5sum
from hrc_bridge.transport import graph
from hrc_bridge.transport.topics import RawSubscriber

TALKER = """
import sys, time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("talker")
pub = rospy.Publisher("chatter", String, queue_size=10)
deadline = time.time() + 20
while pub.get_num_connections() == 0 and time.time() < deadline:
    time.sleep(0.01)
for i in range(50):
    pub.publish("hello %d" % i)   # field args, like rospy
    time.sleep(0.002)
pub.publish(data="done")      # keyword field args
time.sleep(0.5)
"""

LATCHED = """
import time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("latcher")
pub = rospy.Publisher("/state", String, latch=True, queue_size=1)
pub.publish(String("state-1"))
pub.publish(String("state-2"))
print("published", flush=True)
rospy.spin()
"""


def _collect(topic: str, cls: type, n: int, timeout: float = 10.0) -> list:
    got: list = []
    sub = rospy.Subscriber(topic, cls, got.append)
    deadline = time.monotonic() + timeout
    while len(got) < n and time.monotonic() < deadline:
        time.sleep(0.01)
    sub.unregister()
    return got


def test_pubsub_between_processes(ros_graph):
    rospy.init_node("listener", anonymous=True)
    got: list = []
    rospy.Subscriber("/chatter", String, lambda m, arg: got.append((m.data, arg)), callback_args="tag")
    talker = ros_graph.python(TALKER, name="talker")
    ros_graph.wait_for(lambda: got and got[-1][0] == "done", 20, "all messages")
    assert [d for d, _ in got] == [f"hello {i}" for i in range(50)] + ["done"]
    assert {a for _, a in got} == {"tag"}
    assert talker.wait(10) == 0


def test_latched_late_joiner_gets_last_message(ros_graph):
    latcher = ros_graph.python(LATCHED, name="latcher")
    latcher.wait_output("published")
    rospy.init_node("late", anonymous=True)
    time.sleep(0.3)
    msgs = _collect("/state", String, 1)
    assert [m.data for m in msgs] == ["state-2"]
    header = msgs[0]._connection_header
    assert header["callerid"] == "/latcher" and header["latching"] == "1"
    assert header["md5sum"] == String._md5sum


def test_md5_mismatch_no_data_and_one_warning(ros_graph):
    listener = ros_graph.python(
        """
import time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("strict")
got = []
rospy.Subscriber("/mixed", String, got.append)
print("ready", flush=True)
time.sleep(2.5)
print("received", len(got), flush=True)
""", name="strict")
    listener.wait_output("ready")
    rospy.init_node("wrong_type")
    pub = rospy.Publisher("/mixed", Int32, queue_size=10)
    anyone: list = []
    rospy.Subscriber("/mixed", rospy.AnyMsg, anyone.append)  # AnyMsg accepts any md5
    for i in range(20):
        pub.publish(Int32(i))
        time.sleep(0.05)
    assert listener.wait(10) == 0
    assert "received 0" in listener.stdout()
    warnings = [line for line in listener.stderr().splitlines() if "md5sums do not match" in line]
    assert len(warnings) == 1, listener.stderr()
    assert Int32._md5sum in warnings[0] and String._md5sum in warnings[0]
    assert anyone and anyone[0]._type == "std_msgs/Int32" and anyone[0]._md5sum == Int32._md5sum
    assert Int32().deserialize(anyone[-1]._buff).data == 19


def test_header_seq_rewritten_and_raw_bytes_roundtrip(ros_graph):
    rospy.init_node("seq", anonymous=True)
    echo = ros_graph.python(
        """
from hrc_bridge import rospy
from hrc_bridge.msgs.geometry_msgs.msg import PointStamped
rospy.init_node("echo")
out = rospy.Publisher("/seq_out", PointStamped, queue_size=100)
rospy.Subscriber("/seq_in", PointStamped, lambda m: out.publish(m))
print("ready", flush=True)
rospy.spin()
""", name="echo")
    echo.wait_output("ready")
    got: list = []
    raw: list = []
    rospy.Subscriber("/seq_out", PointStamped, got.append)
    RawSubscriber("/seq_out", lambda data, info: raw.append((data, info)))
    pub = rospy.Publisher("/seq_in", PointStamped, queue_size=100)
    ros_graph.wait_for(lambda: pub.get_num_connections() > 0, 10, "echo subscribed")
    ros_graph.wait_for(lambda: graph.tokens("sub", "/seq_out"), 10, "our subscriber visible")
    time.sleep(0.3)
    for _ in range(3):
        pub.publish(PointStamped(header=Header(seq=999, frame_id="f")))
        time.sleep(0.05)
    ros_graph.wait_for(lambda: len(got) >= 3 and len(raw) >= 3, 10, "echoed headers")
    assert [m.header.seq for m in got] == [1, 2, 3]  # rewritten by both publishers, as rospy does
    data, info = raw[0]
    assert info.type == "geometry_msgs/PointStamped" and info.md5sum == PointStamped._md5sum
    assert info.callerid == "/echo" and info.topic == "/seq_out" and not info.latched
    assert info.definition == PointStamped._full_text and info.receipt_time > 0
    assert PointStamped().deserialize(data) == got[0] and got[0].header.frame_id == "f"


def test_raw_publisher_sends_bytes_unchanged(ros_graph):
    rospy.init_node("raw", anonymous=True)
    cls = any_msg_class("std_msgs/String", md5sum("std_msgs/String"), String._full_text)
    pub = rospy.Publisher("/raw_topic", cls, latch=True)
    payload = b"\x05\x00\x00\x00hello"
    pub.publish(rospy.AnyMsg(payload, "std_msgs/String", String._md5sum))
    got = _collect("/raw_topic", String, 1)
    assert [m.data for m in got] == ["hello"]
    infos = [t for t in graph.topics() if t.name == "/raw_topic"]
    assert infos and infos[0].definition == String._full_text and infos[0].latched


def test_bad_input_publish_wrong_type_and_illegal_names(ros_graph):
    rospy.init_node("bad", anonymous=True)
    pub = rospy.Publisher("/typed", String, queue_size=1)
    with pytest.raises(rospy.ROSSerializationException, match=r"std_msgs/String.*std_msgs/Int32"):
        pub.publish(Int32(3))
    with pytest.raises(rospy.ROSSerializationException, match="typed"):
        pub.publish(String(data=12))
    with pytest.raises(rospy.ROSException, match=r"\[bad name\]"):
        rospy.Publisher("bad name", String)
    with pytest.raises(rospy.ROSException, match=r"\[1abc\]"):
        rospy.Subscriber("1abc", String)
    with pytest.raises(rospy.ROSException, match=r"\[a//b\]"):
        rospy.ServiceProxy("a//b", rospy.AnyMsg)
    pub.unregister()
    with pytest.raises(rospy.ROSException, match="unregistered"):
        pub.publish(String("x"))


def test_wait_for_message_and_queue_size(ros_graph):
    rospy.init_node("waiter", anonymous=True)
    with pytest.raises(rospy.ROSException, match="timeout exceeded"):
        rospy.wait_for_message("/nothing", String, timeout=0.3)
    latcher = ros_graph.python(LATCHED, name="latcher")
    latcher.wait_output("published")
    assert rospy.wait_for_message("/state", String, timeout=10).data == "state-2"
    assert ["/state", "std_msgs/String"] in rospy.get_published_topics()
    assert Header._has_header is False


def test_subscriber_queue_size_drops_oldest(ros_graph):
    rospy.init_node("slow_reader", anonymous=True)
    got: list = []

    def slow(m) -> None:
        got.append(int(m.data))
        time.sleep(0.1)

    rospy.Subscriber("/burst", Int32, slow, queue_size=1)
    writer = ros_graph.python(
        """
import time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import Int32
rospy.init_node("burst")
pub = rospy.Publisher("/burst", Int32, queue_size=100)
while pub.get_num_connections() == 0:
    time.sleep(0.01)
time.sleep(0.2)
for i in range(100):
    pub.publish(Int32(i))
print("sent", flush=True)
time.sleep(3)
""", name="burst")
    writer.wait_output("sent")
    ros_graph.wait_for(lambda: got and got[-1] == 99, 10, "the newest message")
    assert len(got) < 20 and got == sorted(got)


def test_node_objects_without_init_node(ros_graph):
    """Tools create Node objects directly; two in one process talk to each other."""
    from hrc_bridge.transport.node import Node
    from hrc_bridge.transport.topics import Publisher, Subscriber

    got: list = []
    with Node("tool_a", anonymous=True) as a, Node("tool_b", argv=["x:=/renamed"]) as b:
        assert b.resolve_name("x") == "/renamed" and a.name.startswith("/tool_a_")
        Subscriber("/renamed", String, got.append, node=a)
        pub = Publisher("x", String, latch=True, node=b)
        pub.publish(String("local"))
        ros_graph.wait_for(lambda: got, 10, "message between two Node objects")
        assert got[0]._connection_header["callerid"] == "/tool_b"
        assert {"/tool_b", a.name} <= set(graph.nodes())
    assert not any(n.startswith("/tool_") for n in graph.nodes())
    with pytest.raises(rospy.ROSInitException):
        rospy.get_name()
