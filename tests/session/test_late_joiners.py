"""Late joiners are safe: each node starts after the publishers of its inputs, whose latched
messages are already up, and handles them the moment it subscribes (no traceback, nothing missed).

One test per node, each on an isolated graph (``ros_graph``): the test process plays the node's
peers (latched publishers, stand-in services), then starts the node as a real process
(``hrc-bridge <command>``) and checks what it does with the latched messages.

- detectors (``aruco-detector``, ``hsv-detector``): latched camera_info, ``/tf_static`` and ONE
  latched image -> markers of that image, in ``/base``; also with camera_info or ``/tf_static``
  coming only after the node has dropped the image for want of it (the image must not be lost);
- controller (``supportive-controller``): latched ArmState of both arms, DoAction services up ->
  it homes both arms and calls the planner's actions;
- recorder (``bag record``): latched topics -> the bag holds them;
- robot (``action-provider``): a latched ``/sim/human`` carry, a released cuff and the
  ``/action_provider/sim/faults`` parameter -> it applies the carry and serves ``list_actions``;
- ros1 bridge (``ros1-bridge``): a latched rospy topic on a real rosmaster -> an hrc_bridge
  subscriber that was up before the bridge receives it;
- builder: tests/baxter/test_baxter_builder.py::test_builder_joins_late_while_an_arm_waits_at_a_hand_over
  (not repeated here).
"""

from __future__ import annotations

import json
import sys
import threading
import time
from pathlib import Path

import numpy as np
import oracle
import pytest
from hrc_bridge.msgs.aruco_msgs.msg import MarkerArray
from hrc_bridge.msgs.baxter_core_msgs.msg import DigitalIOState
from hrc_bridge.msgs.human_robot_collaboration_msgs.msg import ArmState
from hrc_bridge.msgs.sensor_msgs.msg import CameraInfo, Image
from hrc_bridge.msgs.std_msgs.msg import String
from hrc_bridge.msgs.tf2_msgs.msg import TFMessage

from hrc_bridge import rospy
from hrc_bridge.bag import Bag
from hrc_bridge.baxter.actions import DEFAULT_OBJECTS
from hrc_bridge.msg import get_service_class
from hrc_bridge.vision import messages
from hrc_bridge.vision.camera import baxter_hand_camera
from hrc_bridge.vision.sim import Scene, camera_pose

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ros1_bridge"))
from r1b_helpers import Ros1, RosMaster

READY = 90.0  # generous readiness bound: the machine may be heavily loaded


def _clean(proc) -> None:
    """No traceback and no callback error in the node's output."""
    text = proc.stderr() + proc.stdout()
    for bad in ("Traceback", "AttributeError", "bad callback", "Error in callback"):
        assert bad not in text, f"{proc.name}: {bad}\n{text[-4000:]}"


def _wait(predicate, timeout: float, what: str, proc) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        if proc.returncode is not None:
            break
        time.sleep(0.02)
    if predicate():
        return
    raise AssertionError(f"{what} (rc={proc.returncode})\n--- stdout\n{proc.stdout()[-3000:]}"
                         f"\n--- stderr\n{proc.stderr()[-3000:]}")


#: the warning a detector logs when it drops the image for want of the input that comes last
MISSING = {"camera_info": "no camera_info received", "tf_static": "no transform"}


class CameraRig:
    """Latched camera_info, /tf_static base -> camera and ONE latched image of ``arm``'s camera."""

    def __init__(self, arm: str, T_base_camera: np.ndarray, image: np.ndarray, encoding: str) -> None:
        stamp = rospy.Time.now()
        self.messages = {
            "camera_info": messages.camera_info_message(baxter_hand_camera(arm)),
            "tf_static": messages.tf_message(
                [messages.transform_stamped(T_base_camera, "base", f"{arm}_hand_camera", stamp)]),
            "image": messages.array_to_image(image, encoding, stamp, f"/{arm}_hand_camera"),
        }
        self.pubs = {
            "camera_info": rospy.Publisher(f"/cameras/{arm}_hand_camera/camera_info", CameraInfo,
                                           queue_size=1, latch=True),
            "tf_static": rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True),
            "image": rospy.Publisher(f"/cameras/{arm}_hand_camera/image", Image, queue_size=1, latch=True),
        }

    def publish(self, *names: str) -> None:
        for name in names:
            self.pubs[name].publish(self.messages[name])

    def start(self, ros_graph, argv: list[str], name: str, last: str | None):
        """All inputs up, then the node; with ``last``, that input only once the node has dropped
        the latched image for want of it (an input that comes after the image)."""
        self.publish(*[n for n in self.messages if n != last])
        node = ros_graph.spawn(argv, name=name)
        if last is not None:
            node.wait_output(MISSING[last], timeout=READY, stream="stderr")
            self.publish(last)
        return node


@pytest.mark.parametrize("last", [None, "camera_info", "tf_static"])
def test_aruco_detector_joins_late(ros_graph, last):
    rospy.init_node("camera_rig", anonymous=True, disable_signals=True)
    with Scene() as scene:
        truth = scene.add_marker(200, [0.7, 0.15, -0.05], yaw_deg=30)
        T = camera_pose(truth[:3, 3], 0.3, 15, 40, 10)
        image = scene.render(T)
    rig = CameraRig("left", T, image, "rgb8")
    got: list = []
    rospy.Subscriber("/baxter_aruco_left/markers", MarkerArray, got.append, queue_size=10)
    node = rig.start(ros_graph, ["hrc-bridge", "aruco-detector", "--arm", "left"], "aruco", last)
    _wait(lambda: any(m.markers for m in got), READY, "no markers for the latched image", node)
    arr = next(m for m in got if m.markers)
    assert arr.header.frame_id.strip("/") == "base"
    assert [m.id for m in arr.markers] == [200]
    p = arr.markers[0].pose.pose.position
    assert np.allclose([p.x, p.y, p.z], truth[:3, 3], atol=0.02), (p, truth[:3, 3])
    _clean(node)


@pytest.mark.parametrize("last", [None, "camera_info", "tf_static"])
def test_hsv_detector_joins_late(ros_graph, last):
    rospy.init_node("camera_rig", anonymous=True, disable_signals=True)
    camera = baxter_hand_camera("right")
    with Scene(camera=camera) as scene:
        truth = scene.add_object("screwdriver", (0.65, -0.3), yaw_deg=20)
        T = camera_pose([0.7, -0.37, 0.0], 0.42, 5, 0, 0)
        image = scene.render(T)
    rig = CameraRig("right", T, np.ascontiguousarray(image[:, :, ::-1]), "bgr8")
    got: list = []
    rospy.Subscriber("/hsv_detector/objects", MarkerArray, got.append, queue_size=10)
    node = rig.start(ros_graph, ["hrc-bridge", "hsv-detector", "--arm", "right"], "hsv", last)
    _wait(lambda: any(m.markers for m in got), READY, "no objects for the latched image", node)
    arr = next(m for m in got if m.markers)
    assert arr.header.frame_id.strip("/") == "base"
    p = arr.markers[0].pose.pose.position
    assert np.allclose([p.x, p.y], truth[:2, 3], atol=0.03), (p, truth[:3, 3])
    _clean(node)


def test_controller_joins_late(ros_graph):
    """Both arms' ArmState latched and their DoAction services up before the planner starts."""
    rospy.init_node("robot_standin", anonymous=True, disable_signals=True)
    for arm in ("left", "right"):  # as the robot sets them at start-up
        rospy.set_param(f"/action_provider/objects_{arm}", dict(DEFAULT_OBJECTS[arm]))
    states = {
        arm: rospy.Publisher(f"/action_provider/{arm}/state", ArmState, queue_size=1, latch=True)
        for arm in ("left", "right")
    }
    for pub in states.values():
        pub.publish(ArmState(state="DONE", action="home", object=""))
    cuffs = rospy.Publisher("/robot/digital_io/left_upper_button/state", DigitalIOState, queue_size=1,
                            latch=True)
    cuffs.publish(DigitalIOState(state=DigitalIOState.UNPRESSED))
    DoAction = get_service_class("human_robot_collaboration_msgs/DoAction")
    calls: list[tuple[str, str, list[int]]] = []
    lock = threading.Lock()

    def serve(arm):
        def handle(req):
            with lock:
                calls.append((arm, req.action, list(req.objects)))
            return DoAction._response_class(success=True, response="")
        return handle

    services = [rospy.Service(f"/action_provider/service_{arm}", DoAction, serve(arm))  # noqa: F841
                for arm in ("left", "right")]
    node = ros_graph.spawn(["hrc-bridge", "supportive-controller", "--set", "warmup=50", "--max-steps", "2",
                            "--service-timeout", "30", "--call-timeout", "30"], name="controller")
    rc = node.wait(READY * 2)
    assert rc == 1 and "no end after 2 decisions (--max-steps)" in node.stdout(), (
        node.stdout()[-3000:] + node.stderr()[-3000:])
    homes = {arm for arm, action, _ in calls if action == "home"}
    assert homes == {"left", "right"}, calls
    planned = [c for c in calls if c[1] != "home"]  # the two decisions: robot actions on known objects
    assert len(planned) == 2 and all(objects for _, _, objects in planned), calls
    assert node.stdout().count(": ok]") == 2, node.stdout()
    _clean(node)


def test_recorder_joins_late(ros_graph, tmp_path):
    rospy.init_node("latcher", anonymous=True, disable_signals=True)
    a = rospy.Publisher("/late/config", String, queue_size=1, latch=True)
    a.publish(String(data="config before the recorder"))
    b = rospy.Publisher("/late/state", ArmState, queue_size=1, latch=True)
    b.publish(ArmState(state="WAITING", action="get_pass", object="leg_1"))
    out = tmp_path / "late"
    node = ros_graph.spawn(["hrc-bridge", "bag", "record", "-O", str(out), "-l", "1", "/late/config",
                            "/late/state"], name="record")
    assert node.wait(READY) == 0, node.stderr()[-3000:]
    with Bag(f"{out}.bag") as bag:
        got = {topic: msg for topic, msg, _ in bag.read_messages()}
    assert got["/late/config"].data == "config before the recorder"
    assert (got["/late/state"].state, got["/late/state"].object) == ("WAITING", "leg_1")
    _clean(node)


def test_robot_joins_late(ros_graph):
    """A builder's latched carry and cuff state, and the faults parameter, before the robot."""
    rospy.init_node("builder_standin", anonymous=True, disable_signals=True)
    rospy.set_param("/action_provider/sim/faults", {"slip": 0.0, "not_found": 0.0})
    human = rospy.Publisher("/sim/human", String, queue_size=1, latch=True)
    human.publish(String(data=json.dumps({"op": "carry", "object": "leg_1"})))
    cuff = rospy.Publisher("/sim/digital_io/left_upper_button/state", DigitalIOState, queue_size=1,
                           latch=True)
    cuff.publish(DigitalIOState(state=DigitalIOState.UNPRESSED))
    objects: list[dict] = []
    rospy.Subscriber("/sim/objects", String, lambda m: objects.append(json.loads(m.data)), queue_size=10)
    node = ros_graph.spawn(["hrc-bridge", "action-provider", "--real-time-factor", "10", "--no-tts",
                            "--no-render-worker"], name="robot")
    DoAction = get_service_class("human_robot_collaboration_msgs/DoAction")
    rospy.wait_for_service("/action_provider/service_left", timeout=READY)
    reply = rospy.ServiceProxy("/action_provider/service_left", DoAction)("list_actions", [])
    assert reply.success and reply.response == "get, get_pass, home, pass, release", reply
    # the latched carry was applied: leg_1 ends on the workspace (it starts in the left pool)
    _wait(lambda: objects and objects[-1].get("leg_1") == "workspace", READY, f"leg_1 not carried: "
          f"{objects[-1:]}", node)
    assert objects[0].get("leg_1") != "workspace", objects[0]
    assert node.returncode is None
    _clean(node)


@oracle.requires_ros1
def test_ros1_bridge_joins_late(ros_graph, tmp_path):
    """A rospy latched ArmState and an hrc_bridge subscriber are both up; then the bridge starts."""
    master = RosMaster(tmp_path)
    master.start()
    try:
        ros1 = Ros1(ros_graph, master)
        talker = ros1.ros_python(
            "import rospy\n"
            "from human_robot_collaboration_msgs.msg import ArmState\n"
            "rospy.init_node('late_talker')\n"
            "p = rospy.Publisher('/action_provider/left/state', ArmState, queue_size=1, latch=True)\n"
            "p.publish(ArmState('WAITING', 'get_pass', 'leg_2'))\n"
            "print('ready', flush=True)\n"
            "rospy.spin()\n", "talker")
        talker.wait_output("ready", timeout=READY)
        rospy.init_node("hrc_listener", anonymous=True, disable_signals=True)
        got: list = []
        rospy.Subscriber("/action_provider/left/state", ArmState, got.append, queue_size=10)
        bridge = ros1.start_bridge(wait=False)
        _wait(lambda: got, READY, "the latched ROS 1 ArmState did not cross the bridge", bridge)
        assert (got[0].state, got[0].action, got[0].object) == ("WAITING", "get_pass", "leg_2")
        assert got[0]._connection_header["latching"] == "1"
        _clean(bridge)
    finally:
        for proc in ros_graph.processes:
            proc.terminate()
        master.stop()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))
