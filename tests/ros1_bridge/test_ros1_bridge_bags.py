"""Recorders on either side write complete bags of the other side's topics.

The real C++ ``rosbag record`` records hrc_bridge topics, and ``hrc-bridge bag record`` records
rospy topics; both bags are read back with Debian's real ``rosbag`` Python API, which checks the
connection headers (type, md5, full definition, latching) and deserializes every message with
classes generated from each connection's own definition.
"""

from __future__ import annotations

import json
import signal
import sys
import time

import oracle
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
from r1b_helpers import wait_for, wait_line

from hrc_bridge import msg as hmsg
from hrc_bridge.transport.node import Node
from hrc_bridge.transport.topics import Publisher

pytestmark = oracle.requires_ros1

ARMSTATE = "human_robot_collaboration_msgs/ArmState"

READ_BAG = r"""
import json, sys, rosbag, genpy.dynamic
bag = rosbag.Bag(sys.argv[1])
conns = {}
for c in bag._connections.values():
    h = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in c.header.items()}
    keys = ("type", "md5sum", "message_definition", "latching", "callerid")
    conns[c.topic] = {k: h.get(k, "") for k in keys}
msgs = {}
for topic, m, t in bag.read_messages(raw=True):
    cls = genpy.dynamic.generate_dynamic(m[0], conns[topic]["message_definition"])[m[0]]
    obj = cls().deserialize(m[1])
    msgs.setdefault(topic, []).append([obj.state, obj.action, obj.object])
print(json.dumps({"conns": conns, "msgs": msgs}))
"""


def _read(path) -> dict:
    res = oracle.run_py(READ_BAG.replace("sys.argv[1]", repr(str(path))))
    assert res.returncode == 0, res.stderr.decode()
    return json.loads(res.stdout)


def _check_conn(conn: dict, latched: str) -> None:
    assert conn["type"] == ARMSTATE
    assert conn["md5sum"] == hmsg.md5sum(ARMSTATE)
    assert conn["message_definition"] == hmsg.full_text(ARMSTATE)
    assert conn["latching"] == latched


ROS_TALKER = r"""
import rospy
from human_robot_collaboration_msgs.msg import ArmState
rospy.init_node("ros_robot")
latched = rospy.Publisher("/ros_side/left/state", ArmState, queue_size=10, latch=True)
latched.publish(ArmState("START", "home", ""))
plain = rospy.Publisher("/ros_side/chatter", ArmState, queue_size=100)
print("ready", flush=True)
i = 0
while not rospy.is_shutdown():
    plain.publish(ArmState("WORKING", "get", "leg%d" % i))
    i += 1
    rospy.sleep(0.05)
"""



def test_recorders_on_both_sides(ros1, tmp_path):
    """Real ``rosbag record`` of hrc_bridge topics; ``hrc-bridge bag record`` of rospy topics.

    The ROS-side publishers are queued here (``--queue-size``), rospy's asynchronous mode.
    """
    ros1.start_bridge("--queue-size", "100")
    node = Node("hrc_robot")
    state = Publisher("/hrc/left/state", ArmState, latch=True, node=node)
    state.publish(ArmState("START", "home", ""))
    chatter = Publisher("/hrc/chatter", ArmState, node=node)
    ros1.wait_bridge("zenoh -> ROS: /hrc/chatter")
    ros1.wait_bridge("zenoh -> ROS: /hrc/left/state")
    bag = tmp_path / "ros_side.bag"
    env = oracle.base_env(ros1.ros_env)
    rec = ros1.graph.spawn(["/usr/lib/rosbag/record", "-O", str(bag), "/hrc/left/state", "/hrc/chatter"],
                           name="rosbag_record", env=env)
    wait_for(lambda: chatter.get_num_connections() or "Subscribing" in rec.stdout(), 30, "recorder up")
    time.sleep(1.0)
    for i in range(10):
        chatter.publish(ArmState("WORKING", "get", f"leg{i}"))
        time.sleep(0.02)
    time.sleep(0.5)
    rec.popen.send_signal(signal.SIGINT)  # the C++ recorder itself, not a wrapper
    rec.wait(15)
    data = _read(bag)
    _check_conn(data["conns"]["/hrc/left/state"], "1")
    _check_conn(data["conns"]["/hrc/chatter"], "0")
    assert data["conns"]["/hrc/chatter"]["callerid"] == "/hrc_ros1_bridge"
    assert data["msgs"]["/hrc/left/state"] == [["START", "home", ""]]
    assert data["msgs"]["/hrc/chatter"] == [["WORKING", "get", f"leg{i}"] for i in range(10)]

    # the other side: our recorder, rospy publishers
    talker = ros1.ros_python(ROS_TALKER, "talker")
    talker.wait_output("ready", timeout=40)
    ros1.wait_bridge("ROS -> zenoh: /ros_side/chatter")
    bag = tmp_path / "hrc_side.bag"
    rec = ros1.graph.spawn([sys.executable, "-m", "hrc_bridge", "bag", "record", "-O", str(bag),
                            "/ros_side/left/state", "/ros_side/chatter"], name="hrc_record")
    wait_for(lambda: "Recording to" in rec.stderr(), 60, "our recorder up")  # slow to start under load
    time.sleep(3.0)
    rec.signal(signal.SIGINT)
    assert rec.wait(20) == 0, rec.stderr()
    data = _read(bag)
    _check_conn(data["conns"]["/ros_side/left/state"], "1")
    _check_conn(data["conns"]["/ros_side/chatter"], "0")
    assert data["msgs"]["/ros_side/left/state"] == [["START", "home", ""]]
    objects = [m[2] for m in data["msgs"]["/ros_side/chatter"]]
    numbers = [int(o[3:]) for o in objects]
    assert len(numbers) >= 10
    assert numbers == list(range(numbers[0], numbers[0] + len(numbers)))  # none lost, none doubled
    assert wait_line(ros1.bridge, "[ros1-bridge] ROS -> zenoh: /ros_side/left/state")
