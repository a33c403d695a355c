"""The simulated builder (``hrc-bridge builder``) with the robot process, over the transport."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import pytest

from hrc_bridge.testing.graph import RosGraph

FAST = [
    "--leg-time",
    "6",
    "--top-time",
    "4",
    "--fetch-time",
    "3",
    "--reaction",
    "0.5",
    "--answer-delay",
    "0.5",
    "--exit-when-done",
    "--seed",
    "2",
]


class Session:
    def __init__(self, tmp, condition: str, builder: bool = True, rtf: float = 10) -> None:
        self.graph = RosGraph(tmp, core=True)
        self.condition = condition
        self.robot = self.graph.spawn(
            ["hrc-bridge", "action-provider", "--real-time-factor", str(rtf)], name="robot"
        )
        if builder:
            self.start_builder()
        from hrc_bridge import rospy
        from hrc_bridge.msg import get_message_class, get_service_class

        self.rospy = rospy
        rospy.init_node("builder_test", argv=[], disable_signals=True)
        self.state: dict = {}
        self.heard: list[str] = []
        rospy.Subscriber(
            "/builder/state",
            get_message_class("std_msgs/String"),
            lambda m: self.state.update(json.loads(m.data)),
        )
        rospy.Subscriber(
            "/speech_to_text/transcript",
            get_message_class("ros_speech2text/transcript"),
            lambda m: self.heard.append(m.transcript),
        )
        rospy.wait_for_service("/action_provider/service_right", timeout=60)
        rospy.wait_for_service("/svox_tts/speech", timeout=60)
        DoAction = get_service_class("human_robot_collaboration_msgs/DoAction")
        self.right = rospy.ServiceProxy("/action_provider/service_right", DoAction)
        self.say = rospy.ServiceProxy("/svox_tts/speech", get_service_class("svox_tts/Speech"))

    def start_builder(self, *extra: str) -> None:
        self.builder = self.graph.spawn(
            ["hrc-bridge", "builder", "--condition", self.condition, *FAST, *extra], name="builder"
        )

    def ask(self, question: str) -> str:
        n = len(self.heard)
        self.say(5, question, 0)
        deadline = time.monotonic() + 20
        while len(self.heard) == n and time.monotonic() < deadline:
            time.sleep(0.02)
        return self.heard[n] if len(self.heard) > n else ""

    def close(self) -> None:
        self.graph.close()


@pytest.fixture
def session_a(tmp_path):
    s = Session(tmp_path, "A")
    yield s
    s.close()


@pytest.fixture
def session_b(tmp_path):
    s = Session(tmp_path, "B")
    yield s
    s.close()


def test_condition_a_takes_holds_and_finishes(session_a):
    s = session_a
    assert s.ask("Do you want me to hold?") == "Yes"
    r = s.right("get_pass", [1])  # the screwdriver: the builder takes it (upper cuff)
    assert (r.success, r.response) == (True, "")
    r = s.right("hold_leg", [60, 180])  # grasp press, then release press when its subtask is finished
    assert (r.success, r.response) == (True, "")
    assert s.ask("Tell me when you are done.") == "I'm done"  # when its current subtask is finished
    assert s.builder.wait(120) == 0, s.builder.stderr()
    st = s.state
    assert st["done"] and st["holds_accepted"] == 1 and "screwdriver" in st["taken"]
    assert sorted(st["assembled"]) == ["leg_1", "leg_2", "leg_3", "leg_4"]
    assert "screwdriver" not in st["fetched"]  # the robot brought it
    from hrc_bridge.msg import get_message_class

    msg = s.rospy.wait_for_message("/sim/objects", get_message_class("std_msgs/String"), timeout=10)
    objects = json.loads(msg.data)
    assert all(objects[name] == "workspace" for name in ("table_top", "leg_1", "screwdriver", "screws_box"))


def test_builder_leaves_in_the_pool_what_the_robot_is_about_to_bring(tmp_path, request):
    """The demo's step 3: the robot brings the screws box, the screwdriver, then the brackets box,
    each request sent as soon as the previous one answered. The builder, who needs all three for
    her first subtask, starts while the first is on its way. She used to fetch the brackets box
    herself in the gap between two of the robot's actions, so the third get_pass found the pool
    empty ("No object detected")."""
    from hrc_bridge.msg import get_message_class

    s = Session(tmp_path, "A", builder=False)
    request.addfinalizer(s.close)
    states: list[tuple[str, str]] = []
    s.rospy.Subscriber(
        "/action_provider/right/state",
        get_message_class("human_robot_collaboration_msgs/ArmState"),
        lambda m: states.append((m.state, m.action)),
    )
    replies = []
    first = threading.Thread(target=lambda: replies.append(s.right("get_pass", [2])))
    first.start()
    s.graph.wait_for(lambda: ("WORKING", "get_pass") in states, 30, "the first get_pass working")
    # her grace after the robot's last bring is in sim time: at 10x, a loaded machine's second
    # between one reply and the next request is 10 s of it, so the grace is made to cover it
    s.start_builder("--grace", "60")
    first.join(60)
    for oid in (1, 3):
        replies.append(s.right("get_pass", [oid]))
    assert [(r.success, r.response) for r in replies] == [(True, "")] * 3, (replies, s.state)
    s.graph.wait_for(lambda: "brackets_box" in s.state.get("taken", []), 10, "the brackets box taken")
    assert {"screws_box", "screwdriver", "brackets_box"} <= set(s.state["taken"])
    assert not {"screws_box", "screwdriver", "brackets_box"} & set(s.state["fetched"])


def test_condition_b_refuses_holds_with_the_lower_cuff(session_b):
    s = session_b
    assert s.ask("Do you want me to hold?") == "No"
    r = s.right("hold_top", [60, 180])
    assert (r.success, r.response) == (False, "Action killed by user")
    deadline = time.monotonic() + 10
    while s.state.get("holds_refused") != 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    assert s.state["holds_refused"] == 1


def test_builder_bad_arguments():
    res = subprocess.run(
        [sys.executable, "-m", "hrc_bridge", "builder", "--leg-time", "-3"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2 and "--leg-time" in res.stderr


def test_builder_joins_late_while_an_arm_waits_at_a_hand_over(tmp_path, request):
    """Issue 13: the robot side first, an arm already waiting at a pass (its latched /sim/right/
    waiting is up), then the builder. Its callbacks run at once on the latched topics; the state
    they use exists before it subscribes, so it takes the object and the get_pass succeeds."""
    from hrc_bridge.msg import get_message_class

    s = Session(tmp_path, "A", builder=False, rtf=1)  # the pass waits 60 s sim: 60 s for her to start
    request.addfinalizer(s.close)
    waits: list[dict] = []
    s.rospy.Subscriber(
        "/sim/right/waiting", get_message_class("std_msgs/String"), lambda m: waits.append(json.loads(m.data))
    )
    replies = []
    call = threading.Thread(target=lambda: replies.append(s.right("get_pass", [1])))
    call.start()
    waiting = lambda: any(w.get("wait") == "pass" for w in waits)  # noqa: E731
    s.graph.wait_for(waiting, 60, "the right arm waiting at a pass")
    s.start_builder()
    call.join(90)
    assert [(r.success, r.response) for r in replies] == [(True, "")], s.builder.stderr()
    s.graph.wait_for(lambda: "screwdriver" in s.state.get("taken", []), 10, "the screwdriver taken")
    assert "Traceback" not in s.builder.stderr()
