"""Process-level tests: the robot process (``hrc-bridge action-provider``) over the real transport.

One robot process serves the whole module (starting pybullet and Baxter takes seconds); the test
process joins its graph as a client, plays the human through the simulation interface
(``/sim/digital_io/...`` presses, ``/sim/<arm>/waiting``) and checks the original interfaces.
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import pytest

from hrc_bridge.testing.graph import RosGraph

ROBOT_ARGS = ["--real-time-factor", "10", "--seed", "1"]  # cuff waits of 60 sim s = 6 wall s


class Client:
    """The test's node: service proxies, recorders and an automatic human for the cuff waits."""

    def __init__(self) -> None:
        from hrc_bridge import rospy
        from hrc_bridge.msg import get_message_class, get_service_class

        self.rospy = rospy
        self.M = get_message_class
        rospy.init_node("baxter_test", argv=[], disable_signals=True)
        DoAction = get_service_class("human_robot_collaboration_msgs/DoAction")
        rospy.wait_for_service("/action_provider/service_right", timeout=60)
        self.srv = {
            a: rospy.ServiceProxy(f"/action_provider/service_{a}", DoAction) for a in ("left", "right")
        }
        self.states: dict[str, list[tuple[str, str, str]]] = {"left": [], "right": []}
        self.auto: dict[str, str | None] = {"left": "upper", "right": "upper"}
        self.clock = 0.0
        self.lock = threading.Lock()
        DIO = self.M("baxter_core_msgs/DigitalIOState")
        self.press_pub = {
            (a, b): rospy.Publisher(f"/sim/digital_io/{a}_{b}_button/state", DIO, queue_size=10)
            for a in ("left", "right")
            for b in ("upper", "lower")
        }
        self.buttons: list[tuple[str, int]] = []
        self.subs = [
            rospy.Subscriber("/clock", self.M("rosgraph_msgs/Clock"), self._on_clock, queue_size=1),
        ]
        for arm in ("left", "right"):
            self.subs.append(
                rospy.Subscriber(
                    f"/action_provider/{arm}/state",
                    self.M("human_robot_collaboration_msgs/ArmState"),
                    lambda m, a=arm: self.states[a].append((m.state, m.action, m.object)),
                )
            )
            self.subs.append(
                rospy.Subscriber(
                    f"/sim/{arm}/waiting", self.M("std_msgs/String"), lambda m, a=arm: self._on_wait(a, m)
                )
            )
            self.subs.append(
                rospy.Subscriber(
                    f"/robot/digital_io/{arm}_upper_button/state",
                    DIO,
                    lambda m, a=arm: self.buttons.append((a, m.state)),
                )
            )
        self.waits: dict[str, dict] = {"left": {}, "right": {}}
        deadline = time.monotonic() + 30
        while not (self.states["left"] and self.states["right"]) and time.monotonic() < deadline:
            time.sleep(0.05)

    def _on_clock(self, m) -> None:
        self.clock = m.clock.to_sec()

    def _on_wait(self, arm: str, m) -> None:
        info = json.loads(m.data)
        self.waits[arm] = info
        button = self.auto[arm]
        if info and button:
            threading.Timer(0.05, self.press, (arm, button)).start()

    def press(self, arm: str, button: str) -> None:
        DIO = self.M("baxter_core_msgs/DigitalIOState")
        self.press_pub[(arm, button)].publish(DIO(state=1))
        self.press_pub[(arm, button)].publish(DIO(state=0))

    def call(self, arm: str, action: str, objects: list[int]):
        return self.srv[arm](action, objects)

    def wait_state(self, arm: str, state: str, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.states[arm] and self.states[arm][-1][0] == state:
                return
            time.sleep(0.01)
        raise AssertionError(f"{arm} never reached {state}: {self.states[arm][-5:]}")


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    graph = RosGraph(tmp_path_factory.mktemp("baxter_graph"), core=True)
    proc = graph.spawn(["hrc-bridge", "action-provider", *ROBOT_ARGS], name="robot")
    try:
        client = Client()
        assert proc.returncode is None, proc.stderr()
        yield graph, client
    finally:
        graph.close()


def test_listings_byte_identical(robot):
    _, c = robot
    expected = {
        ("left", "list_actions"): "get, get_pass, home, pass, release",
        ("right", "list_actions"): "cleanup, get, get_pass, hold_leg, hold_top, home, pass, release",
        ("left", "list_objects"): "[150] leg_1, [151] leg_2, [152] leg_3, [153] leg_4, [200] table_top",
        ("right", "list_objects"): "[1] screwdriver, [2] screws_box, [3] brackets_box",
    }
    for (arm, action), text in expected.items():
        r = c.call(arm, action, [])
        assert r.success is True and r.response.encode() == text.encode()
    assert c.rospy.get_param("/action_provider/objects_right") == {
        "screwdriver": 1,
        "screws_box": 2,
        "brackets_box": 3,
    }


def test_get_pass_arm_state_sequence_and_take(robot):
    _, c = robot
    c.states["left"].clear()
    c.buttons.clear()
    r = c.call("left", "get_pass", [150, 151, 152, 153])
    assert (r.success, r.response) == (True, "")
    c.wait_state("left", "DONE")
    seq = c.states["left"]
    assert seq[0][1:] == ("get_pass", "")
    assert seq[1] == ("WORKING", "get_pass", "leg_1")  # the first requested id
    assert seq[2][0:2] == ("DONE", "get_pass") and seq[2][2].startswith("leg_")  # the chosen one
    assert len(seq) == 3
    assert ("left", 1) in c.buttons  # the human's press appeared on the robot's cuff topic


def test_every_right_action(robot):
    _, c = robot
    for action, objects in (
        ("get", [2]),
        ("pass", [2]),
        ("get_pass", [1]),
        ("cleanup", [1]),
        ("cleanup", [2]),
        ("hold_leg", [60, 180]),
        ("hold_top", [60, 180]),
        ("home", []),
        ("release", []),
    ):
        r = c.call("right", action, objects)
        assert (action, r.success, r.response) == (action, True, "")


def test_every_left_action_and_failures(robot):
    _, c = robot
    for action, objects, expected in (
        ("get", [200], (True, "")),
        ("pass", [200], (True, "")),
        ("home", [], (True, "")),
        ("release", [], (False, "Action failed")),  # empty vacuum gripper
        ("pass", [200], (False, "Action failed")),  # no get before
        ("get", [999], (False, "Requested object not available in DB")),
        ("get_pass", [], (False, "Requested object not available in DB")),
        ("dance", [150], (False, "Requested action not available in DB")),
        ("hold_top", [60, 180], (False, "Requested action not available in DB")),
        ("get", [200], (False, "No object detected")),  # the table top was passed to the human
    ):
        r = c.call("left", action, objects)
        assert (action, r.success, r.response) == (action, *expected)


@pytest.mark.parametrize(
    ("fault", "response"),
    [
        ("ik", "Inverse Kinematics failed"),
        ("no_ir", "No callback from the IR sensor"),
        ("not_found", "No object detected"),
    ],
)
def test_injected_faults(robot, fault, response):
    _, c = robot
    c.rospy.set_param("/action_provider/sim/faults", {fault: 1.0})
    try:
        r = c.call("right", "get", [3])
    finally:
        c.rospy.set_param("/action_provider/sim/faults", {})
    assert (r.success, r.response) == (False, response)


def _endpoint(c):
    m = c.rospy.wait_for_message(
        "/robot/limb/right/endpoint_state", c.M("baxter_core_msgs/EndpointState"), timeout=10
    )
    return m.pose.position


@pytest.mark.parametrize("recovery", [True, False])
def test_kill_by_lower_cuff_and_recovery(robot, recovery):
    _, c = robot
    c.rospy.set_param("/action_provider/internal_recovery", recovery)
    c.auto["right"] = None
    result = {}
    try:
        t = threading.Thread(target=lambda: result.update(r=c.call("right", "hold_leg", [60, 180])))
        t.start()
        deadline = time.monotonic() + 30
        while not c.waits["right"] and time.monotonic() < deadline:
            time.sleep(0.01)
        c.press("right", "lower")
        t.join(30)
    finally:
        c.auto["right"] = "upper"
        c.rospy.set_param("/action_provider/internal_recovery", True)
    assert (result["r"].success, result["r"].response) == (False, "Action killed by user")
    c.wait_state("right", "ERROR")
    assert [s[0] for s in c.states["right"][-3:]] == ["WORKING", "KILLED", "ERROR"]
    t0 = c.clock
    while c.clock < t0 + 6:
        time.sleep(0.02)
    pos = _endpoint(c)
    at_home = abs(pos.x - 0.051) < 0.03 and abs(pos.y + 0.751) < 0.03
    assert at_home is recovery  # recovery homes the arm; without it the arm stays at the hold pose
    c.call("right", "home", [])


def test_request_while_busy_queues(robot):
    _, c = robot
    c.auto["left"] = None
    out = {}
    try:
        t = threading.Thread(target=lambda: out.update(first=c.call("left", "get_pass", [151, 152, 153])))
        t.start()
        c.wait_state("left", "WORKING")
        t0 = time.monotonic()
        listing = c.call("left", "list_actions", [])
        assert time.monotonic() - t0 < 2.0 and listing.response == "get, get_pass, home, pass, release"
        t2 = threading.Thread(target=lambda: out.update(second=c.call("left", "home", [])))
        t2.start()
        while not c.waits["left"]:
            time.sleep(0.01)
        assert "second" not in out  # queued behind the running get_pass
        working = c.states["left"][-1]
        c.press("left", "upper")
        t.join(30)
        t2.join(30)
    finally:
        c.auto["left"] = "upper"
    assert (out["first"].success, out["first"].response) == (True, "")
    assert working[0] == "WORKING" and working[2].startswith("leg_")  # not reset by the queued call
    assert (out["second"].success, out["second"].response) == (True, "")


def test_cameras_speech_display_topics(robot):
    _, c = robot
    M = c.M
    img = c.rospy.wait_for_message("/cameras/left_hand_camera/image", M("sensor_msgs/Image"), timeout=20)
    assert (img.width, img.height, img.encoding, len(img.data)) == (640, 400, "bgr8", 640 * 400 * 3)
    info = c.rospy.wait_for_message(
        "/cameras/right_hand_camera/camera_info", M("sensor_msgs/CameraInfo"), timeout=20
    )
    assert info.header.frame_id == "right_hand_camera" and info.P[0] > 0
    js = c.rospy.wait_for_message("/robot/joint_states", M("sensor_msgs/JointState"), timeout=10)
    assert "left_s0" in js.name and "r_gripper_l_finger_joint" in js.name and len(js.name) == 19
    rng = c.rospy.wait_for_message("/robot/range/left_hand_range/state", M("sensor_msgs/Range"), timeout=10)
    assert rng.max_range == pytest.approx(0.4)
    heard = []
    sub = c.rospy.Subscriber("/svox_tts/speech_output", M("std_msgs/String"), lambda m: heard.append(m.data))
    time.sleep(0.5)
    from hrc_bridge.msg import get_service_class

    speech = c.rospy.ServiceProxy("/svox_tts/speech", get_service_class("svox_tts/Speech"))
    t0 = c.clock
    r = speech(5, "I believe we are done here.", 0)
    assert r.success and c.clock - t0 > 1.5  # blocks for the simulated playback
    assert speech(33, "", 0).value == 55
    deadline = time.monotonic() + 5
    while not heard and time.monotonic() < deadline:
        time.sleep(0.02)
    sub.unregister()
    assert heard == ["I believe we are done here."]
    disp = c.rospy.wait_for_message("/robot/xdisplay", M("sensor_msgs/Image"), timeout=20)
    assert (disp.width, disp.height, disp.encoding) == (1024, 600, "bgr8")


def test_bad_command_line():
    for argv in (["--fault-ik", "2"], ["--real-time-factor", "-1"]):
        res = subprocess.run(
            [sys.executable, "-m", "hrc_bridge", "action-provider", *argv],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert res.returncode == 2
        assert len(res.stderr.strip().splitlines()) == 1 and "action-provider" in res.stderr
