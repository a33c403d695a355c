"""The bridge survives the ROS master restarting and nodes dying; it fails clearly without ROS."""

from __future__ import annotations

import subprocess
import sys

import oracle
import pytest
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction
from r1b_helpers import wait_for

from hrc_bridge.ros1_bridge.cli import main
from hrc_bridge.transport.node import Node
from hrc_bridge.transport.services import Service
from hrc_bridge.transport.topics import Publisher, Subscriber

ROS_TALKER = r"""
import sys, rospy
from human_robot_collaboration_msgs.msg import ArmState
rospy.init_node("ros_talker")
pub = rospy.Publisher("/ros_side/state", ArmState, queue_size=100)
print("ready", flush=True)
i = 0
while not rospy.is_shutdown():
    i += 1
    pub.publish(ArmState(sys.argv[1], "", str(i)))
    rospy.sleep(0.05)
"""

ROS_LISTENER = r"""
import rospy
from human_robot_collaboration_msgs.msg import ArmState
rospy.init_node("ros_listener")
rospy.Subscriber("/hrc/state", ArmState, lambda m: print("got", m.state, flush=True))
print("ready", flush=True)
rospy.spin()
"""


@oracle.requires_ros1
def test_master_restart_is_survived(ros1):
    ros1.start_bridge()
    node = Node("hrc_side")
    got: list = []
    Subscriber("/ros_side/state", ArmState, lambda m: got.append(m.state), node=node)
    pub = Publisher("/hrc/state", ArmState, node=node)
    calls: list = []
    Service("/hrc/service", DoAction, lambda req: (calls.append(req.action), (True, "ok"))[1], node=node)
    ros1.wait_bridge("zenoh -> ROS: service /hrc/service")
    talker = ros1.ros_python(ROS_TALKER, "talker1", "before")
    wait_for(lambda: "before" in got, 40, "messages before the restart")
    talker.terminate()

    ros1.master.restart()  # a new master: it knows none of the bridge's registrations
    ros1.wait_bridge("ROS master is back", timeout=40)
    talker2 = ros1.ros_python(ROS_TALKER, "talker2", "after")
    wait_for(lambda: "after" in got, 40, "messages after the restart")
    listener = ros1.ros_python(ROS_LISTENER, "listener")
    listener.wait_output("ready", timeout=40)

    def delivered() -> bool:
        pub.publish(ArmState("hrc_after", "", ""))
        return "got hrc_after" in listener.stdout()

    wait_for(delivered, 40, "hrc publisher re-registered with the new master")
    res = ros1.ros_tool(["/usr/bin/rosservice", "call", "/hrc/service", "{action: 'again', objects: []}"])
    assert res.returncode == 0 and "success: True" in res.stdout, res.stderr
    assert calls == ["again"]
    assert ros1.bridge.returncode is None
    talker2.terminate()


@oracle.requires_ros1
def test_nodes_dying_on_either_side(ros1):
    ros1.start_bridge()
    node = Node("hrc_side")
    got: list = []
    Subscriber("/ros_side/state", ArmState, lambda m: got.append(m.state), node=node)
    talker = ros1.ros_python(ROS_TALKER, "talker1", "first")
    wait_for(lambda: "first" in got, 40, "messages of the first ROS node")
    talker.kill()  # SIGKILL: the master still lists it, its connection just drops
    ros1.wait_bridge("/ros_side/state [human_robot_collaboration_msgs/ArmState]: no ROS publisher", 30)
    talker2 = ros1.ros_python(ROS_TALKER, "talker2", "second")  # same node name: replaces it
    wait_for(lambda: "second" in got, 40, "messages of the replacement ROS node")
    talker2.terminate()

    # an hrc_bridge publisher process dies: its mirror goes; a new one is mirrored again
    code = r"""
import sys, time
from hrc_bridge import rospy
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
rospy.init_node("hrc_talker")
pub = rospy.Publisher("/hrc/state", ArmState, queue_size=10)
while not rospy.is_shutdown():
    pub.publish(ArmState(sys.argv[1], "", ""))
    time.sleep(0.05)
"""
    listener = ros1.ros_python(ROS_LISTENER, "listener")
    listener.wait_output("ready", timeout=40)
    hrc1 = ros1.graph.python(code, name="hrc_talker1", args=["one"])
    listener.wait_output("got one", timeout=40)
    hrc1.kill()
    ros1.wait_bridge("zenoh -> ROS: /hrc/state gone", timeout=30)
    hrc2 = ros1.graph.python(code, name="hrc_talker2", args=["two"])
    listener.wait_output("got two", timeout=40)
    hrc2.terminate()
    assert ros1.bridge.returncode is None


def test_bad_options_are_one_line(monkeypatch, capsys):
    """Option errors are one line each (in-process: the bridge never imports ROS's rospy)."""
    monkeypatch.delenv("ROS_MASTER_URI", raising=False)
    for argv, expected in (([], "ROS_MASTER_URI"),
                           (["--master", "http://127.0.0.1:9", "--allow", "("], "bad regular expression"),
                           (["--master", "http://127.0.0.1:9", "--bridge-ns", "a/b"], "--bridge-ns 'a/b'"),
                           (["--master", "http://127.0.0.1:9", "--name", "a b"], "not a ROS base name")):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert expected in err and len(err.strip().splitlines()) == 1, err
    with pytest.raises(SystemExit) as exc:
        main(["--interval", "0"])
    assert exc.value.code == 2 and "--interval" in capsys.readouterr().err
    assert "rospy" not in sys.modules or "hrc_bridge" in sys.modules["rospy"].__name__


@oracle.requires_ros1
def test_no_master_is_one_line():
    port = oracle.free_port()  # nobody listens there
    res = subprocess.run([sys.executable, "-m", "hrc_bridge", "ros1-bridge", "--master", f"http://127.0.0.1:{port}",
                          "--master-timeout", "1"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    expected = f"hrc-bridge ros1-bridge: no ROS master at http://127.0.0.1:{port} after 1 s"
    assert res.stderr.strip().splitlines() == [expected]
