"""actionlib over hrc_bridge: goal, feedback, result, cancel, preemption by a newer goal, abort, the
five topics and their ~5 Hz status, and the generated action types against ROS 1's."""

from __future__ import annotations

import json
import threading
import time

import oracle
import pytest
from hrc_bridge.msgs.actionlib_msgs.msg import GoalID
from hrc_bridge.msgs.std_msgs.msg import Header

from hrc_bridge import actionlib, rospy
from hrc_bridge.actionlib import CommState, GoalStatus
from hrc_bridge.msg import Time, get_message_class, md5sum, serialize
from hrc_bridge.transport import graph

TWO_INTS_ACTION = "int64 a\nint64 b\n---\nint64 sum\n---\n"

#: run by Debian's python: the actionlib/TwoInts* types and the bytes of a goal and a result
ROS1_TWO_INTS = """
import io, json, genpy
from actionlib.msg import CLASSES
from actionlib_msgs.msg import GoalID, GoalStatus
from std_msgs.msg import Header
gid = GoalID(genpy.Time(4, 5), "g-1")
goal = TwoIntsActionGoal(Header(3, genpy.Time(1, 2), "f"), gid, TwoIntsGoal(7, -9))
result = TwoIntsActionResult(Header(4, genpy.Time(6, 7), ""), GoalStatus(gid, GoalStatus.SUCCEEDED, "ok"),
                             TwoIntsResult(-2))
wire = {}
for m in (goal, result):
    b = io.BytesIO()
    m.serialize(b)
    wire[m._type] = b.getvalue().hex()
print(json.dumps({"types": {c._type: [c._md5sum, c._full_text] for c in [CLASSES]}, "wire": wire}))
"""


def _countdown_types(cli):
    actionlib.load_package_path([cli.data])
    names = ("CountdownAction", "CountdownGoal", "CountdownResult")
    return [get_message_class(f"hrc_test_actions/{n}") for n in names]


def test_simple_action_client_goal_feedback_cancel_abort(cli, ros_graph):
    action, goal_cls, _ = _countdown_types(cli)
    server = cli.exec_script("countdown_server.py", package_path=True)
    server.wait_output("ready", 20)
    rospy.init_node("countdown_tester", anonymous=True)
    client = actionlib.SimpleActionClient("countdown", action)
    assert client.wait_for_server(rospy.Duration(15)), server.stderr()

    # 1. to the end: active_cb, three feedbacks (with our own message type inside), done_cb, result
    events: list = []
    done = threading.Event()

    def on_done(state, result):
        events.append(("done", state, result.outcome))
        done.set()

    client.send_goal(goal_cls(start=3, period=0.05), done_cb=on_done,
                     active_cb=lambda: events.append(("active",)),
                     feedback_cb=lambda fb: events.append(("fb", fb.remaining, fb.last.label)))
    assert client.wait_for_result(rospy.Duration(15))
    assert client.get_state() == GoalStatus.SUCCEEDED
    assert client.get_result().final == 0 and client.get_result().outcome == "done"
    assert done.wait(5)
    assert events == [("active",), ("fb", 3, "step"), ("fb", 2, "step"), ("fb", 1, "step"),
                      ("done", GoalStatus.SUCCEEDED, "done")]

    # 2. cancelled while active: PREEMPTED with the server's partial result and status text
    client.send_goal(goal_cls(start=1000, period=0.02))
    ros_graph.wait_for(lambda: client.get_state() == GoalStatus.ACTIVE, 10, "goal active")
    client.cancel_goal()
    assert client.wait_for_result(rospy.Duration(15))
    assert client.get_state() == GoalStatus.PREEMPTED
    assert client.get_result().outcome == "preempted" and 0 < client.get_result().final < 1000
    assert client.get_goal_status_text().startswith("stopped at ")

    # 3. rejected input: ABORTED with the text the server gave
    state = client.send_goal_and_wait(goal_cls(start=-4, period=0.1), rospy.Duration(15))
    assert state == GoalStatus.ABORTED
    assert client.get_goal_status_text() == "negative start" and client.get_result().final == -4

    # 4. execute_timeout: send_goal_and_wait cancels a goal that takes too long
    t0 = time.monotonic()
    slow = goal_cls(start=1000, period=0.02)
    state = client.send_goal_and_wait(slow, rospy.Duration(0.4), rospy.Duration(10))
    assert state == GoalStatus.PREEMPTED and time.monotonic() - t0 < 8

    # 5. a newer goal preempts the running one (SimpleActionServer semantics), seen with ActionClient
    ac = actionlib.ActionClient("countdown", action)
    assert ac.wait_for_server(rospy.Duration(15))
    first = ac.send_goal(goal_cls(start=1000, period=0.02))
    ros_graph.wait_for(lambda: first.get_comm_state() == CommState.ACTIVE, 10, "first goal active")
    second = ac.send_goal(goal_cls(start=2, period=0.02))
    ros_graph.wait_for(lambda: second.get_comm_state() == CommState.DONE, 15, "second goal done")
    ros_graph.wait_for(lambda: first.get_comm_state() == CommState.DONE, 15, "first goal done")
    assert first.get_terminal_state() == GoalStatus.PREEMPTED
    assert first.get_goal_status_text().startswith("stopped at ")  # execute_cb saw the preempt request
    assert second.get_terminal_state() == GoalStatus.SUCCEEDED and second.get_result().outcome == "done"

    # 6. cancel_all_goals preempts whatever runs
    client.send_goal(goal_cls(start=1000, period=0.02))
    ros_graph.wait_for(lambda: client.get_state() == GoalStatus.ACTIVE, 10, "goal active")
    client.cancel_all_goals()
    assert client.wait_for_result(rospy.Duration(15)) and client.get_state() == GoalStatus.PREEMPTED


def test_action_topics_status_rate_and_exec_client(cli, ros_graph):
    _countdown_types(cli)
    server = cli.exec_script("countdown_server.py", package_path=True)
    server.wait_output("ready", 20)
    rospy.init_node("status_watcher", anonymous=True)
    stamps: list[float] = []
    sub = rospy.Subscriber("/countdown/status", get_message_class("actionlib_msgs/GoalStatusArray"),
                           lambda m: stamps.append(time.monotonic()))
    client = cli.exec_script("countdown_client.py", package_path=True)
    assert client.wait(40) == 0, client.stderr()
    lines = client.stdout().splitlines()
    # as in ROS, feedback published the instant a goal starts may precede the client's feedback
    # connection, and the last feedback travels on another topic than the result, which may
    # overtake it: the first or the last value may be missing, what came must be in order
    assert lines[0] in ("state SUCCEEDED final 0 feedback [3, 2, 1]",
                        "state SUCCEEDED final 0 feedback [2, 1]",
                        "state SUCCEEDED final 0 feedback [3, 2]")
    assert lines[1:] == ["state PREEMPTED outcome preempted"]
    # the five topics, with actionlib's types and the server/client roles
    pubs = {(t.name, t.type) for t in graph.topics(definitions=False) if t.node == "/countdown_server"}
    subs = {(t.name, t.type) for t in graph.subscriptions() if t.node == "/countdown_server"}
    assert pubs >= {("/countdown/status", "actionlib_msgs/GoalStatusArray"),
                    ("/countdown/feedback", "hrc_test_actions/CountdownActionFeedback"),
                    ("/countdown/result", "hrc_test_actions/CountdownActionResult")}
    assert subs >= {("/countdown/goal", "hrc_test_actions/CountdownActionGoal"),
                    ("/countdown/cancel", "actionlib_msgs/GoalID")}
    # idle, the server publishes its status at actionlib_status_frequency (5 Hz)
    time.sleep(0.3)
    start = len(stamps)
    time.sleep(2.0)
    rate = (len(stamps) - start) / 2.0
    sub.unregister()
    assert 3.5 <= rate <= 7.0, rate


def test_action_definitions_match_genaction():
    texts = actionlib.action_definitions("actionlib/TwoInts", TWO_INTS_ACTION)
    assert list(texts) == [f"actionlib/TwoInts{s}" for s in actionlib.ACTION_SUFFIXES]
    assert texts["actionlib/TwoIntsFeedback"] == actionlib.AUTOGEN + "\n"
    full = actionlib.action_full_texts("actionlib/TwoInts", TWO_INTS_ACTION)
    assert full["actionlib/TwoIntsActionGoal"].startswith(actionlib.AUTOGEN + "\nHeader header\n")
    # md5s: ours (from the .action text) == the type store's Noetic actionlib/TwoInts* == ROS 1's
    from hrc_bridge.msg.spec import md5_of_texts, md5_text, parse_msg
    from hrc_bridge.msg.types import Registry, registry

    overlay = Registry(parent=registry())
    for name, body in texts.items():
        overlay.add_msg(parse_msg(body, name))
    for name in texts:
        spec = overlay.msg_spec(name)
        assert md5_of_texts(md5_text(spec, overlay.md5sum)) == md5sum(name), name
    with pytest.raises(actionlib.ActionException, match="two '---'"):
        actionlib.action_definitions("pkg/Bad", "int32 a\n---\nint32 b\n")
    with pytest.raises(actionlib.ActionException, match="package/Name"):
        actionlib.action_definitions("NoPackage", TWO_INTS_ACTION)


@oracle.requires_ros1
def test_action_types_match_ros1_actionlib():
    classes = ", ".join(f"TwoInts{s}" for s in actionlib.ACTION_SUFFIXES)
    code = ROS1_TWO_INTS.replace("CLASSES", classes)
    proc = oracle.run_py(code)
    assert proc.returncode == 0, proc.stderr
    ros1 = json.loads(proc.stdout)
    full = actionlib.action_full_texts("actionlib/TwoInts", TWO_INTS_ACTION)
    for name, (md5, text) in ros1["types"].items():
        assert md5sum(name) == md5, name
        assert full[name] == text, name  # genaction + genmsg full text, byte for byte
    # what our action server and client put on the wire is what ROS 1 actionlib sends
    cls = {s: get_message_class(f"actionlib/TwoInts{s}") for s in ("ActionGoal", "Goal", "ActionResult")}
    cls["Result"] = get_message_class("actionlib/TwoIntsResult")
    goal = cls["ActionGoal"](Header(3, Time(1, 2), "f"), GoalID(Time(4, 5), "g-1"), cls["Goal"](7, -9))
    result = cls["ActionResult"](Header(4, Time(6, 7), ""), GoalStatus(GoalID(Time(4, 5), "g-1"),
                                 GoalStatus.SUCCEEDED, "ok"), cls["Result"](-2))
    assert serialize(goal).hex() == ros1["wire"]["actionlib/TwoIntsActionGoal"]
    assert serialize(result).hex() == ros1["wire"]["actionlib/TwoIntsActionResult"]


def test_action_server_goal_handles_reject_recall_and_forget(ros_graph):
    """ActionServer/ActionClient (no Simple wrappers) in one node: GoalStatus transitions by hand."""
    ros_graph.core.params.set("/two/status_list_timeout", 0.5)
    rospy.init_node("handles", anonymous=True)
    action = get_message_class("actionlib/TwoIntsAction")
    goal_cls = get_message_class("actionlib/TwoIntsGoal")
    result_cls = get_message_class("actionlib/TwoIntsResult")
    handles: dict[int, actionlib.ServerGoalHandle] = {}
    cancelled: list[int] = []

    def on_goal(gh):
        goal = gh.get_goal()
        if goal.a < 0:
            gh.set_rejected(result_cls(sum=-1), "negative")
        elif goal.a == 0:
            gh.set_accepted()
            gh.set_succeeded(result_cls(sum=goal.a + goal.b), "sum")
        else:
            handles[goal.a] = gh  # left PENDING: the test decides

    server = actionlib.ActionServer("two", action, on_goal, lambda gh: cancelled.append(gh.get_goal().a),
                                    auto_start=False)
    server.start()
    client = actionlib.ActionClient("two", action)
    assert client.wait_for_server(rospy.Duration(10))
    transitions: list[int] = []
    done = client.send_goal(goal_cls(0, 5), transition_cb=lambda gh: transitions.append(gh.get_comm_state()))
    rejected = client.send_goal(goal_cls(-1, 0))
    pending = client.send_goal(goal_cls(1, 0))
    old = client.send_goal(goal_cls(2, 0))
    wait = ros_graph.wait_for
    wait(lambda: done.get_comm_state() == CommState.DONE, 10, "goal done")
    assert done.get_terminal_state() == GoalStatus.SUCCEEDED and done.get_result().sum == 5
    assert transitions[-1] == CommState.DONE and CommState.ACTIVE in transitions
    wait(lambda: rejected.get_comm_state() == CommState.DONE, 10, "goal rejected")
    assert rejected.get_terminal_state() == GoalStatus.REJECTED
    assert rejected.get_goal_status_text() == "negative"
    # a cancel of a goal that is still PENDING: RECALLING, the user's cancel callback, then RECALLED
    wait(lambda: 1 in handles and pending.get_comm_state() == CommState.PENDING, 10, "goal pending")
    pending.cancel()
    wait(lambda: cancelled == [1], 10, "cancel callback")
    assert handles[1].get_goal_status().status == GoalStatus.RECALLING
    handles[1].set_canceled()
    wait(lambda: pending.get_comm_state() == CommState.DONE, 10, "goal recalled")
    assert pending.get_terminal_state() == GoalStatus.RECALLED
    # accepted, then preempted by a cancel of everything stamped up to now
    wait(lambda: 2 in handles, 10, "second pending goal")
    handles[2].set_accepted()
    wait(lambda: old.get_comm_state() == CommState.ACTIVE, 10, "goal active")
    client.cancel_goals_at_and_before_time(rospy.Time.now())
    wait(lambda: cancelled == [1, 2], 10, "cancel by stamp")
    assert handles[2].get_goal_status().status == GoalStatus.PREEMPTING
    handles[2].set_canceled(result_cls(sum=7))
    wait(lambda: old.get_comm_state() == CommState.DONE, 10, "goal preempted")
    assert old.get_terminal_state() == GoalStatus.PREEMPTED and old.get_result().sum == 7
    # illegal transitions are refused (logged), the status stays terminal
    handles[2].set_succeeded()
    assert handles[2].get_goal_status().status == GoalStatus.PREEMPTED
    # terminal goals leave the status list after status_list_timeout (0.5 s here)
    wait(lambda: not server.status_list, 10, "status list emptied")
    server.stop()
    client.stop()
