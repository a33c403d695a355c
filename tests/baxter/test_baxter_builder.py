"""The simulated builder (``hrc-bridge builder``) with the robot process, over the transport."""

from __future__ import annotations

import json
import subprocess
import sys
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
    def __init__(self, tmp, condition: str) -> None:
        self.graph = RosGraph(tmp, core=True)
        self.robot = self.graph.spawn(
            ["hrc-bridge", "action-provider", "--real-time-factor", "10"], name="robot"
        )
        self.builder = self.graph.spawn(
            ["hrc-bridge", "builder", "--condition", condition, *FAST], name="builder"
        )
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
