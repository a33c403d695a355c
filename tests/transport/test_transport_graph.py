"""Sim time, /rosout, graph introspection and the rendezvous mesh, with real processes."""

from __future__ import annotations

import re
import time

import pytest
from hrc_bridge.msgs.std_msgs.msg import String

from hrc_bridge import rospy
from hrc_bridge.msg import get_message_class
from hrc_bridge.transport import graph

Clock = get_message_class("rosgraph_msgs/Clock")
Log = get_message_class("rosgraph_msgs/Log")

CLOCK = """
import time
from hrc_bridge import rospy
from hrc_bridge.msg import get_message_class
Clock = get_message_class("rosgraph_msgs/Clock")
rospy.init_node("sim_clock", disable_rostime=True)
pub = rospy.Publisher("/clock", Clock, queue_size=1)
t = 1000.0
while not rospy.is_shutdown():
    pub.publish(Clock(clock=rospy.Time.from_sec(t)))
    t += 0.1          # 10x faster than the wall clock
    time.sleep(0.01)
"""


def test_sim_time_follows_clock_publisher(ros_graph):
    ros_graph.core.params.set("/use_sim_time", True)
    rospy.init_node("sim_user", anonymous=True)
    assert rospy.get_time() == 0.0  # no /clock yet: time is zero, as in ROS 1
    ros_graph.python(CLOCK, name="clock")
    ros_graph.wait_for(lambda: rospy.get_time() >= 1000.0, 15, "first /clock")
    start_sim, start_wall = rospy.get_time(), time.monotonic()
    rospy.sleep(3.0)
    waited_sim, waited_wall = rospy.get_time() - start_sim, time.monotonic() - start_wall
    assert waited_sim >= 3.0
    assert waited_wall < 2.7  # the clock runs 10x: a wall-clock sleep would take 3 s
    rate = rospy.Rate(2)  # 0.5 s of sim time each
    t0 = rospy.Time.now()
    for _ in range(3):
        rate.sleep()
    assert (rospy.Time.now() - t0).to_sec() >= 1.0
    ticks: list = []
    timer = rospy.Timer(rospy.Duration(0.5), ticks.append)
    ros_graph.wait_for(lambda: len(ticks) >= 3, 10, "sim-time timer ticks")
    timer.shutdown()
    assert ticks[1].current_expected - ticks[0].current_expected == rospy.Duration(0.5)


def test_sim_time_moving_backwards_interrupts_sleep(ros_graph):
    ros_graph.core.params.set("/use_sim_time", True)
    rospy.init_node("rewinder", anonymous=True)
    pub = rospy.Publisher("/clock", Clock, queue_size=1)
    pub.publish(Clock(clock=rospy.Time(50)))
    ros_graph.wait_for(lambda: rospy.get_time() == 50.0, 10, "own /clock")

    import threading

    def rewind() -> None:
        time.sleep(0.3)
        pub.publish(Clock(clock=rospy.Time(10)))

    threading.Thread(target=rewind, daemon=True).start()
    with pytest.raises(rospy.ROSTimeMovedBackwardsException):
        rospy.sleep(5.0)


def test_rosout_latched_per_node_and_aggregated(ros_graph):
    rospy.init_node("log_reader", anonymous=True)
    agg: list = []
    rospy.Subscriber("/rosout_agg", Log, agg.append)
    time.sleep(0.3)
    talker = ros_graph.python(
        """
import time
from hrc_bridge import rospy
rospy.init_node("chatty")
for i in range(3):
    rospy.loginfo("hello rosout %d", i)
    rospy.logwarn_once("only once")
    rospy.logerr_throttle(60, "throttled")
rospy.logdebug("not shown")
print("logged", flush=True)
rospy.spin()
""", name="chatty")
    talker.wait_output("logged")
    ros_graph.wait_for(lambda: len([m for m in agg if m.name == "/chatty"]) >= 5, 10, "aggregated logs")
    mine = [m for m in agg if m.name == "/chatty"]
    assert [m.msg for m in mine] == [
        "hello rosout 0", "only once", "throttled", "hello rosout 1", "hello rosout 2"]
    assert [m.level for m in mine[:3]] == [Log.INFO, Log.WARN, Log.ERROR]
    assert mine[0].file == "<string>" and mine[0].line == 6 and "/rosout" in mine[0].topics
    assert re.search(r"^\[INFO\] \[\d+\.\d+\]: hello rosout 0$", talker.stdout(), re.M)
    assert "[WARN]" in talker.stderr() and "not shown" not in talker.stdout()
    late = rospy.wait_for_message("/rosout", Log, timeout=10)  # latched: each node's last line
    assert late.msg in ("hello rosout 2",) or late.name != "/chatty"
    latched = {t.node for t in graph.topics() if t.name == "/rosout" and t.latched}
    assert "/chatty" in latched


def test_graph_introspection_and_watch(ros_graph):
    events: list = []
    watcher = graph.watch(lambda ev, info: events.append((ev, info.name, info.node, info.definition)))
    child = ros_graph.python(
        """
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("introspected")
rospy.Publisher("/graph_topic", String, queue_size=1)
print("ready", flush=True)
rospy.spin()
""", name="introspected")
    child.wait_output("ready")
    ros_graph.wait_for(lambda: ("added", "/graph_topic", "/introspected", String._full_text) in events, 10,
                       "watch: topic added with definition")
    assert "/introspected" in graph.nodes()
    info = graph.node_info("/introspected")
    assert info is not None and [p.name for p in info.publications] == ["/graph_topic", "/rosout"]
    topic = next(t for t in graph.topics() if t.name == "/graph_topic")
    assert (topic.type, topic.md5sum, topic.latched) == ("std_msgs/String", String._md5sum, False)
    child.terminate()
    ros_graph.wait_for(lambda: any(e[0] == "removed" and e[1] == "/graph_topic" for e in events), 10,
                       "watch: topic removed")
    watcher.close()
    assert "/introspected" not in graph.nodes()


MESH_NODE = """
import sys, time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
role = sys.argv[1]
rospy.init_node(role)
if role == "pub":
    pub = rospy.Publisher("/mesh", String, queue_size=100)
    n = 0
    while not rospy.is_shutdown():
        pub.publish(String(str(n)))
        n += 1
        time.sleep(0.02)
elif role != "holder":
    rospy.Subscriber("/mesh", String, lambda m: print(role, "got", m.data, flush=True))
print(role, "up", flush=True)
rospy.spin()
"""


def _count(proc, role: str) -> int:
    return proc.stdout().count(f"{role} got")


def test_mesh_survives_rendezvous_holder_exit(ros_graph_nocore):
    g = ros_graph_nocore
    holder = g.python(MESH_NODE, name="holder", args=["holder"])
    holder.wait_output("holder up")
    sub = g.python(MESH_NODE, name="sub", args=["sub"])
    g.python(MESH_NODE, name="pub", args=["pub"])
    g.wait_for(lambda: _count(sub, "sub") > 5, 15, "sub receives through the mesh")
    holder.terminate()
    assert holder.returncode is not None
    before = _count(sub, "sub")
    g.wait_for(lambda: _count(sub, "sub") > before + 20, 10, "traffic after the holder left")
    late = g.python(MESH_NODE, name="late", args=["late"])  # takes the port over; the others rejoin
    g.wait_for(lambda: _count(late, "late") > 5, 15, "a process started later joins the mesh")


def test_sigint_and_sigterm_shut_down_cleanly(ros_graph):
    import signal

    code = """
from hrc_bridge import rospy
rospy.init_node("sig")
rospy.on_shutdown(lambda: print("hook ran", flush=True))
ticks = []
rospy.Timer(rospy.Duration(0.05), ticks.append)
print("spinning", flush=True)
rospy.spin()
print("after spin", rospy.is_shutdown(), len(ticks) > 2, flush=True)
"""
    for sig in (signal.SIGINT, signal.SIGTERM):
        proc = ros_graph.python(code, name=f"sig{int(sig)}")
        proc.wait_output("spinning")
        time.sleep(0.4)
        proc.signal(sig)
        assert proc.wait(10) == 0, proc.stderr()
        assert "hook ran" in proc.stdout() and "after spin True True" in proc.stdout()
        assert "Traceback" not in proc.stderr()
