"""Topics across the bridge, both ways, against real rospy nodes (Debian ROS 1)."""

from __future__ import annotations

import sys
import threading
import time

import oracle
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
from r1b_helpers import wait_for, wait_line

from hrc_bridge import msg as hmsg
from hrc_bridge.transport import graph
from hrc_bridge.transport.node import Node
from hrc_bridge.transport.topics import Publisher, Subscriber

pytestmark = oracle.requires_ros1

ARMSTATE = "human_robot_collaboration_msgs/ArmState"

ROS_TALKER = r"""
import sys, rospy
from human_robot_collaboration_msgs.msg import ArmState
rospy.init_node(sys.argv[1])
latched = rospy.Publisher("/action_provider/left/state", ArmState, queue_size=10, latch=True)
latched.publish(ArmState("START", "home", "none"))
plain = rospy.Publisher("/ros_side/chatter", ArmState, queue_size=100)
print("ready", flush=True)
i = 0
while not rospy.is_shutdown():
    i += 1
    plain.publish(ArmState("WORKING", "get", "leg%d" % i))
    rospy.sleep(0.05)
"""

ROS_LISTENER = r"""
import sys, rospy
from human_robot_collaboration_msgs.msg import ArmState
rospy.init_node("ros_listener")
def cb(m):
    h = m._connection_header
    print("got", m.state, m.action, m.object, h["type"], h["md5sum"], h["latching"], h["callerid"],
          repr(h["message_definition"]), flush=True)
rospy.Subscriber(sys.argv[1], ArmState, cb)
print("ready", flush=True)
rospy.spin()
"""


def test_armstate_both_ways_with_latching(ros1):
    """rospy ArmState -> hrc_bridge subscriber and hrc_bridge ArmState -> rospy subscriber."""
    ros1.start_bridge()
    talker = ros1.ros_python(ROS_TALKER, "talker", "talker")
    talker.wait_output("ready", timeout=40)
    node = Node("hrc_listener")
    latched: list = []
    plain: list = []
    Subscriber("/action_provider/left/state", ArmState, latched.append, node=node)
    Subscriber("/ros_side/chatter", ArmState, plain.append, node=node)
    wait_for(lambda: latched and len(plain) >= 5, 40, "ArmState from rospy")
    first = latched[0]
    assert (first.state, first.action, first.object) == ("START", "home", "none")
    header = first._connection_header
    assert header["type"] == ARMSTATE
    assert header["md5sum"] == hmsg.md5sum(ARMSTATE)
    assert header["message_definition"] == hmsg.full_text(ARMSTATE)
    assert header["latching"] == "1"
    assert header["callerid"] == "/hrc_ros1_bridge"
    objects = [m.object for m in plain]
    numbers = [int(o[3:]) for o in objects]
    assert numbers == sorted(numbers) and len(set(numbers)) == len(numbers)  # in order, no duplicates
    assert plain[0]._connection_header["latching"] == "0"
    # hrc_bridge tools see the ROS publication with its type, md5, definition and latching
    infos = [t for t in graph.topics() if t.name == "/action_provider/left/state"]
    assert [(t.node, t.type, t.md5sum, t.definition, t.latched) for t in infos] == [
        ("/hrc_ros1_bridge", ARMSTATE, hmsg.md5sum(ARMSTATE), hmsg.full_text(ARMSTATE), True)]
    # a late hrc subscriber still gets the latched state (latched across the bridge)
    late: list = []
    Subscriber("/action_provider/left/state", ArmState, late.append, node=Node("hrc_late"))
    wait_for(lambda: late, 20, "latched ArmState for a late subscriber")
    assert late[0].state == "START"

    # and the reverse: an hrc_bridge (latched) publisher, a rospy subscriber
    node = Node("hrc_talker")
    pub = Publisher("/action_provider/right/state", ArmState, latch=True, node=node)
    pub.publish(ArmState("DONE", "get", "seat"))
    ros1.wait_bridge("zenoh -> ROS: /action_provider/right/state")
    listener = ros1.ros_python(ROS_LISTENER, "listener", "/action_provider/right/state")
    line = wait_line(listener, "got DONE", timeout=40)  # latched: sent before the listener existed
    fields = line.split(" ", 8)
    assert fields[1:4] == ["DONE", "get", "seat"]
    assert fields[4] == ARMSTATE and fields[5] == hmsg.md5sum(ARMSTATE)
    assert fields[6] == "1" and fields[7] == "/hrc_ros1_bridge"
    assert eval(fields[8]) == hmsg.full_text(ARMSTATE)
    for i in range(3):
        pub.publish(ArmState("WORKING", "pass", f"leg{i}"))
    listener.wait_output("got WORKING pass leg2", timeout=20)


def test_no_loop_with_publishers_on_both_sides(ros1):
    """One topic with a publisher and a subscriber on each side: every message arrives once.

    The same bridge filters topics: ``--allow`` and ``--deny`` regexes on whole names.
    """
    ros1.start_bridge("--allow", "/shared|/public/.*|/secret/.*", "--deny", "/secret/.*")
    node = Node("hrc_both")
    Publisher("/secret/plan", ArmState, node=node).publish(ArmState("S", "", ""))
    Publisher("/public/plan", ArmState, node=node).publish(ArmState("P", "", ""))
    Publisher("/elsewhere", ArmState, node=node).publish(ArmState("E", "", ""))
    got: list = []
    lock = threading.Lock()

    def on(m):
        with lock:
            got.append(m.object)

    Subscriber("/shared", ArmState, on, node=node)
    pub = Publisher("/shared", ArmState, node=node)
    talker = ros1.ros_python(r"""
import rospy
from human_robot_collaboration_msgs.msg import ArmState
rospy.init_node("ros_both")
seen = []
rospy.Subscriber("/shared", ArmState, lambda m: seen.append(m.object))
pub = rospy.Publisher("/shared", ArmState, queue_size=100)
print("ready", flush=True)
while pub.get_num_connections() == 0 and not rospy.is_shutdown():
    rospy.sleep(0.05)
rospy.sleep(0.5)
for i in range(20):
    pub.publish(ArmState("R", "", "ros%d" % i))
    rospy.sleep(0.01)
deadline = rospy.get_time() + 5.0
while len([s for s in seen if s.startswith("hrc")]) < 20 and rospy.get_time() < deadline:
    rospy.sleep(0.05)
rospy.sleep(0.5)
print("seen", " ".join(seen), flush=True)
""", "ros_both")
    talker.wait_output("ready", timeout=40)
    ros1.wait_bridge("zenoh -> ROS: /shared", timeout=30)
    ros1.wait_bridge("ROS -> zenoh: /shared", timeout=30)
    time.sleep(0.5)
    for i in range(20):
        pub.publish(ArmState("H", "", f"hrc{i}"))
        time.sleep(0.01)
    seen = wait_line(talker, "seen", timeout=30).split()[1:]
    ros_seen_hrc = [s for s in seen if s.startswith("hrc")]
    assert ros_seen_hrc == [f"hrc{i}" for i in range(20)]  # once each, none of its own came back
    # rospy delivers a node's own messages to its subscriber; the bridge must not add a second copy
    assert [s for s in seen if s.startswith("ros")] == [f"ros{i}" for i in range(20)]
    with lock:
        hrc_seen_ros = [s for s in got if s.startswith("ros")]
        own = [s for s in got if s.startswith("hrc")]
    assert hrc_seen_ros == [f"ros{i}" for i in range(20)]
    assert own == [f"hrc{i}" for i in range(20)]  # local delivery only: the bridge sent none back
    # a second bridge of the same name would take the first one's traffic for its own: refused
    twin = ros1.graph.spawn([sys.executable, "-m", "hrc_bridge", "ros1-bridge"], name="twin",
                            env={k: v for k, v in ros1.ros_env.items() if k.startswith("ROS_")})
    assert twin.wait(60) == 2
    assert "already runs" in twin.stderr() and len(twin.stderr().strip().splitlines()) == 1
    topics = ros1.ros_tool(["/usr/bin/rostopic", "list"]).stdout.split()
    assert "/public/plan" in topics and "/shared" in topics
    assert "/secret/plan" not in topics and "/elsewhere" not in topics
    assert "/secret/plan" not in ros1.bridge.stdout() and "/elsewhere" not in ros1.bridge.stdout()


# A zenoh-bridge-ros1 elsewhere, on the wire exactly as zenoh-bridge-ros1 writes it: data on
# <hex(type)>/<md5>/*/<topic> with no attachment, an empty ALOHA beacon every second, no liveliness.
FOREIGN_BRIDGE = r"""
import sys, time, zenoh
from hrc_bridge import msg
from hrc_bridge.transport import keys
from hrc_bridge.transport.session import open_session
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
s = open_session()
t = "human_robot_collaboration_msgs/ArmState"
md5 = msg.md5sum(t)
beacon = s.declare_publisher(keys.discovery_key("pub", t, md5, "/foreign/state"),
                             congestion_control=zenoh.CongestionControl.DROP,
                             priority=zenoh.Priority.BACKGROUND, reliability=zenoh.Reliability.BEST_EFFORT)
data = s.declare_publisher(keys.data_key(t, md5, "/foreign/state"))
i = 0
while True:
    if i % 10 == 0:
        beacon.put(b"")
    data.put(msg.serialize(ArmState("FOREIGN", "", str(i))))
    i += 1
    time.sleep(0.1)
"""


def test_topics_of_a_zenoh_bridge_ros1_are_mirrored(ros1):
    """Resources announced only by zenoh-bridge-ros1 beacons reach ROS, and go when beacons stop."""
    ros1.start_bridge()
    foreign = ros1.graph.python(FOREIGN_BRIDGE, name="foreign_bridge")
    listener = ros1.ros_python(ROS_LISTENER, "listener", "/foreign/state")
    line = wait_line(listener, "got FOREIGN", timeout=40)
    fields = line.split(" ", 8)
    assert fields[4] == ARMSTATE and fields[5] == hmsg.md5sum(ARMSTATE)
    assert eval(fields[8]) == hmsg.full_text(ARMSTATE)  # no definition on that wire: ours by md5
    foreign.kill()
    ros1.wait_bridge("zenoh -> ROS: /foreign/state gone", timeout=20)
