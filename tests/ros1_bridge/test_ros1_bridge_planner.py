"""The original planner-side pattern across the bridge: hrc_bridge's real planner process
(``hrc-bridge supportive-controller``) drives an action provider that lives on the ROS 1 side.

The ROS side is a small rospy stand-in for the C++ action provider and the TTS node: DoAction
services of both arms (``/action_provider/service_left|right``) and ``/svox_tts/speech``, each call
logged. The planner homes both arms, then maps its decisions onto DoAction calls and speech, all of
which cross the bridge as raw TCPROS <-> zenoh service calls. The robot's parameters (its objects)
are set by the stand-in on the ROS master only, as the robot's launch file does: the planner
reads them through the bridge, the joined graph's one parameter server.
"""

from __future__ import annotations

import json
import sys

import oracle

pytestmark = oracle.requires_ros1

ROS_ROBOT = r"""
import json, sys, rospy
from human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
from svox_tts.srv import Speech, SpeechResponse
rospy.init_node("action_provider")
rospy.set_param("/action_provider/objects_left", json.loads(sys.argv[1]))
rospy.set_param("/action_provider/objects_right", json.loads(sys.argv[2]))
def arm_server(arm):
    def handle(req):
        # one write per line: the two arms' services run on different threads
        sys.stdout.write("call %s %s %s\n" % (arm, req.action, list(req.objects)))
        sys.stdout.flush()
        rospy.sleep(0.05)
        return DoActionResponse(True, "")
    return handle
for arm in ("left", "right"):
    rospy.Service("/action_provider/service_%s" % arm, DoAction, arm_server(arm))
def say(req):
    sys.stdout.write("say %r\n" % req.string)
    sys.stdout.flush()
    return SpeechResponse(True, "", 0)
rospy.Service("/svox_tts/speech", Speech, say)
print("ready", flush=True)
rospy.spin()
"""

OBJECTS_LEFT = {"table_top": 200, "leg_1": 150, "leg_2": 151, "leg_3": 152, "leg_4": 153}
OBJECTS_RIGHT = {"screwdriver": 1, "screws_box": 2, "brackets_box": 3}


def test_planner_drives_ros1_action_provider(ros1_nocore):
    ros1 = ros1_nocore
    robot = ros1.ros_python(ROS_ROBOT, "ros_robot", json.dumps(OBJECTS_LEFT), json.dumps(OBJECTS_RIGHT))
    robot.wait_output("ready", timeout=40)
    ros1.start_bridge("--ros-to-zenoh-only")  # the planner only calls: nothing to mirror into ROS
    ros1.wait_bridge("serving the ROS master's parameters")
    argv = [sys.executable, "-m", "hrc_bridge", "supportive-controller", "--max-steps", "3",
            "--service-timeout", "20", "--call-timeout", "20"]
    planner = ros1.graph.spawn(argv, name="planner")
    code = planner.wait(90)
    out = planner.stdout()
    calls = [ln.split(" ", 3)[1:] for ln in robot.stdout().splitlines() if ln.startswith("call ")]
    assert sorted(map(tuple, calls[:2])) == [("left", "home", "[]"), ("right", "home", "[]")], robot.stdout()
    steps = [ln for ln in out.splitlines() if ln.startswith("step ")]
    assert len(steps) == 3, out + planner.stderr()
    # every decision's robot call reached the ROS side, with the planner's own arguments, and its
    # success came back as the observation 'none'
    decisions = calls[2:2 + len(steps)]
    assert len(decisions) == 3
    for step, (arm, action, objects) in zip(steps, decisions, strict=True):
        assert f"[{arm} {action} {objects}: ok]" in step and "-> none" in step
    assert "aborting: no end after 3 decisions" in out
    assert code == 1  # the --max-steps abort
    assert "zenoh -> ROS" not in ros1.bridge.stdout()
    assert all(action == "home" for _, action, _ in calls[5:]), robot.stdout() + out  # homes afterwards
