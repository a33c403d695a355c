"""One graph across the bridge: the ROS master's parameters, nodes and services seen from hrc_bridge.

The ROS side sets its parameters the way a robot's launch file does (global, namespaced and
private ones, on the master only); the hrc_bridge side has no parameter server of its own, so
the bridge serves the master's. An hrc_bridge node reads them and sets one that Debian's
``rosparam`` reads back; our tools list the ROS side's nodes and services.
"""

from __future__ import annotations

import json
import subprocess
import sys

import oracle
from r1b_helpers import wait_for

pytestmark = oracle.requires_ros1

ROS_ROBOT = r"""
import rospy
from human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
rospy.init_node("action_provider")
rospy.set_param("/use_sim_time", False)
rospy.set_param("/action_provider/objects_left", {"table_top": 200, "leg_1": 150})
rospy.set_param("~arm_speed", 0.25)
rospy.set_param("/robot/limits", {"effort": [1.5, 2.5], "name": "baxter"})
rospy.Service("/action_provider/ping", DoAction, lambda req: DoActionResponse(True, "pong " + req.action))
print("ready", flush=True)
rospy.spin()
"""

HRC_NODE = r"""
import json
from hrc_bridge import rospy
rospy.init_node("action_provider_client", anonymous=False)
out = {
    "objects": rospy.get_param("/action_provider/objects_left"),
    "sim": rospy.get_param("/use_sim_time"),
    "speed": rospy.get_param("/action_provider/arm_speed"),
    "limits": rospy.get_param("/robot/limits"),
    "has": rospy.has_param("/robot/limits/effort"),
    "missing": rospy.get_param("/not/there", "default"),
    "search": rospy.search_param("use_sim_time"),
}
rospy.set_param("~answer", 42)
rospy.set_param("/shared/plan", {"steps": ["leg_1", "leg_2"]})
rospy.delete_param("/robot/limits/name")
out["names"] = sorted(n for n in rospy.get_param_names() if n.startswith(("/robot", "/shared")))
print(json.dumps(out), flush=True)
"""


def test_master_parameters_nodes_and_services_seen_from_hrc(ros1_nocore):
    ros1 = ros1_nocore
    robot = ros1.ros_python(ROS_ROBOT, "ros_robot")
    robot.wait_output("ready", timeout=40)
    ros1.start_bridge()
    ros1.wait_bridge("serving the ROS master's parameters")
    node = ros1.graph.python(HRC_NODE, name="hrc_node")
    assert node.wait(60) == 0, node.stderr()
    out = json.loads(node.stdout().strip().splitlines()[-1])
    assert out["objects"] == {"table_top": 200, "leg_1": 150}
    assert out["sim"] is False
    assert out["speed"] == 0.25
    assert out["limits"] == {"effort": [1.5, 2.5], "name": "baxter"}
    assert out["has"] is True and out["missing"] == "default"
    assert out["search"] == "/use_sim_time"
    assert out["names"] == ["/robot/limits/effort", "/shared/plan/steps"]
    # what the hrc_bridge node set is on the ROS master: Debian's rosparam reads it
    res = ros1.ros_tool(["/usr/bin/rosparam", "get", "/action_provider_client/answer"])
    assert res.stdout.strip() == "42", res.stderr
    res = ros1.ros_tool(["/usr/bin/rosparam", "get", "/shared/plan/steps"])
    assert res.stdout.split() == ["-", "leg_1", "-", "leg_2"], res.stderr

    def tool(*argv: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "hrc_bridge", *argv], env=ros1.graph.env,
                              capture_output=True, text=True, timeout=60)

    res = tool("param", "get", "/action_provider/objects_left")
    assert res.returncode == 0 and "table_top" in res.stdout, res.stderr
    res = tool("param", "set", "/use_sim_time", "true")
    assert res.returncode == 0, res.stderr
    assert ros1.ros_tool(["/usr/bin/rosparam", "get", "/use_sim_time"]).stdout.strip() == "true"
    res = tool("param", "get", "/no/such/param")
    assert res.returncode != 0 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    # the ROS side's nodes and services, as our tools list them
    wait_for(lambda: "/action_provider" in tool("node", "list").stdout.split(), 20, "ROS node listed")
    wait_for(lambda: "/action_provider/ping" in tool("service", "list").stdout.split(), 20, "service listed")
    res = tool("service", "call", "/action_provider/ping", "{action: home}")
    assert res.returncode == 0 and "pong home" in res.stdout, res.stdout + res.stderr


def test_bridge_leaves_parameters_to_a_server_already_running(ros1):
    """With ``hrc-bridge core`` on the hrc_bridge side already, the bridge does not add a second server."""
    ros1.start_bridge()
    ros1.wait_bridge("a parameter server already answers on the hrc_bridge side")
    ros1.graph.core.params.set("/core_only", 1)
    res = ros1.ros_tool(["/usr/bin/rosparam", "get", "/core_only"])
    assert res.returncode != 0
