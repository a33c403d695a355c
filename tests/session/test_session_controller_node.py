"""The supportive controller process: its command line's one-line errors, ``--task``, and a late
start against a graph whose latched topics are already up (cuff pressed, a transcript)."""

from __future__ import annotations

import json
import subprocess
import sys
import threading

from hrc_bridge.msgs.baxter_core_msgs.msg import DigitalIOState
from hrc_bridge.msgs.ros_speech2text.msg import transcript
from hrc_bridge.msgs.std_msgs.msg import String

from hrc_bridge import rospy
from hrc_bridge.controller.cli import main as controller_main
from hrc_bridge.session.recording import CALLS_TOPIC, CONFIG_TOPIC, TRANSCRIPT_TOPIC, button_topic

SHELF = {
    "name": "shelf",
    "objects": ["leg", "screwdriver", "screws", "top"],
    "nodes": {
        "name": "Shelf", "id": 0, "parent": None, "combination": "Sequential", "attributes": [],
        "children": [
            {"name": f"Mount leg-{i}", "id": i + 1, "parent": 0, "combination": None,
             "attributes": ["human"], "hold": "v", "children": [],
             "conditions": [["consumes", "leg"], ["uses", "screwdriver"], ["uses", "screws"]]}
            for i in range(2)
        ],
    },
}


def controller(*argv: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hrc_bridge", "supportive-controller", *argv],
                          capture_output=True, text=True, timeout=120, cwd=cwd)


def test_bad_task_and_bad_set_give_one_line_errors(tmp_path, capsys, monkeypatch):
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2")
    monkeypatch.chdir(tmp_path)
    for argv, expected in [
        (["--task", str(bad)], "bad.json: malformed JSON at line 1"),
        (["--task", str(tmp_path / "none.json")], "none.json: cannot read"),
        (["--set", "cost_hold=abc"], "--set cost_hold=abc: expected a number"),
        (["--set", "iterations=2.5"], "--set iterations=2.5: expected a whole number"),
        (["--set", "ask_hold=1"], "--set ask_hold=1: expected true or false"),
        (["--set", "no_such=1"], "--set no_such=1: unknown planner parameter"),
        (["--set", "cost_hold"], "--set cost_hold: expected NAME=VALUE"),
        (["--task", str(bad), "--from-bag", "session_A.bag"], "--task and --from-bag exclude each other"),
    ]:
        assert controller_main(argv) == 2, argv
        lines = capsys.readouterr().err.strip().splitlines()
        assert lines == [f"hrc-bridge supportive-controller: {expected}"] or (
            len(lines) == 1 and expected in lines[0]), (argv, lines)
    proc = controller("--set", "cost_hold=abc", cwd=tmp_path)  # as a process: one line, rc 2
    assert proc.returncode == 2
    assert proc.stderr == "hrc-bridge supportive-controller: --set cost_hold=abc: expected a number\n"


def test_late_controller_on_a_custom_task_with_latched_inputs(ros_graph, tmp_path):
    """The robot side is up before the controller: its parameters are set, the left upper cuff is
    held pressed and a transcript was said, both latched. The controller's callbacks run the moment
    it subscribes; it must count the press and the transcript (no AttributeError), and it plans
    the user's task."""
    task = tmp_path / "shelf.json"
    task.write_text(json.dumps(SHELF))
    rospy.init_node("robot_side", anonymous=True, disable_signals=True)
    rospy.set_param("/action_provider/objects_left", {"leg_1": 150, "leg_2": 151})
    rospy.set_param("/action_provider/objects_right", {"screwdriver": 1, "screws_box": 2})
    pressed = rospy.Publisher(button_topic("left"), DigitalIOState, queue_size=1, latch=True)
    pressed.publish(DigitalIOState(state=DigitalIOState.PRESSED))
    heard = rospy.Publisher(TRANSCRIPT_TOPIC, transcript, queue_size=1, latch=True)
    heard.publish(transcript(transcript="I'm done", confidence=1.0))
    records: list[dict] = []
    configs: list[dict] = []
    got = threading.Event()

    def on_calls(msg):
        records.append(json.loads(msg.data))
        if {r["kind"] for r in records} >= {"press", "heard"}:
            got.set()

    rospy.Subscriber(CALLS_TOPIC, String, on_calls, queue_size=100)
    rospy.Subscriber(CONFIG_TOPIC, String, lambda m: configs.append(json.loads(m.data)), queue_size=1)
    proc = ros_graph.spawn([sys.executable, "-m", "hrc_bridge", "supportive-controller", "--task", str(task),
                            "--set", "warmup=50", "--service-timeout", "3"], name="controller")
    assert proc.wait(90) == 1  # no robot services: it aborts after its timeout
    assert got.wait(10), (records, proc.stdout(), proc.stderr())
    press = next(r for r in records if r["kind"] == "press")
    assert press["arm"] == "left"
    assert next(r for r in records if r["kind"] == "heard")["text"] == "I'm done"
    assert "Traceback" not in proc.stderr() and "AttributeError" not in proc.stderr() + proc.stdout()
    assert "/action_provider/service_left did not appear" in proc.stdout()
    ros_graph.wait_for(lambda: configs, 10, "the latched session config")
    assert configs[0]["planner"]["task"]["name"] == "shelf"
    assert configs[0]["objects_left"] == {"leg": [150, 151]}
