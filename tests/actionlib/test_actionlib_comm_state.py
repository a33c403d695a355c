"""The client's goal state machine against the orders in which its three topics can arrive.

Status, feedback and result come on separate topics, each handled by its own thread, so a status
array the server sent before it received a goal can be handled after that goal's feedback. These
tests replay such orders on the real state machine (no transport needed: the machine is fed the
messages the subscribers would hand it).
"""

from __future__ import annotations

from hrc_bridge.msgs.actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray

from hrc_bridge.actionlib.action_client import ClientGoalHandle, CommState, CommStateMachine
from hrc_bridge.msg import Time, get_message_class

ACTION = get_message_class("actionlib/TwoIntsAction")


def _machine() -> tuple[CommStateMachine, list]:
    a = ACTION()
    goal = type(a.action_goal)()
    goal.goal_id = GoalID(stamp=Time(100, 0), id="/tester-1-100.000")
    cancels: list = []
    return CommStateMachine(goal, None, None, lambda g: None, cancels.append), cancels


def _status(secs: int, *entries: tuple[str, int]) -> GoalStatusArray:
    array = GoalStatusArray()
    array.header.stamp = Time(secs, 0)
    array.status_list = [GoalStatus(goal_id=GoalID(id=i), status=s) for i, s in entries]
    return array


def _feedback(csm: CommStateMachine, secs: int, status: int):
    fb = type(ACTION().action_feedback)()
    fb.header.stamp = Time(secs, 0)
    fb.status = GoalStatus(goal_id=GoalID(id=csm.action_goal.goal_id.id), status=status)
    return fb


def test_comm_state_stale_status_after_feedback_is_not_lost():
    csm, _ = _machine()
    gid = csm.action_goal.goal_id.id
    csm.update_feedback(_feedback(csm, 102, GoalStatus.ACTIVE))  # feedback first: ACTIVE
    assert csm.state == CommState.ACTIVE
    csm.update_status(_status(101))  # sent before the server had the goal: no news
    assert csm.state == CommState.ACTIVE
    csm.update_status(_status(102, (gid, GoalStatus.ACTIVE)))
    csm.update_status(_status(101))  # older than what we know: still no news
    assert csm.state == CommState.ACTIVE and csm.latest_goal_status.status == GoalStatus.ACTIVE
    csm.update_status(_status(108))  # sent after the server showed the goal: it forgot it
    assert csm.state == CommState.DONE and csm.latest_goal_status.status == GoalStatus.LOST


def test_comm_state_cancel_before_ack_then_stale_status_is_not_lost():
    csm, cancels = _machine()
    ClientGoalHandle(csm).cancel()
    assert csm.state == CommState.WAITING_FOR_CANCEL_ACK and len(cancels) == 1
    csm.update_status(_status(99))  # nothing from the server about this goal yet
    assert csm.state == CommState.WAITING_FOR_CANCEL_ACK
    csm.update_status(_status(101, (csm.action_goal.goal_id.id, GoalStatus.PREEMPTING)))
    assert csm.state == CommState.PREEMPTING


def test_comm_state_unstamped_status_is_taken_at_face_value():
    csm, _ = _machine()
    csm.update_status(_status(0, (csm.action_goal.goal_id.id, GoalStatus.ACTIVE)))
    assert csm.state == CommState.ACTIVE
    csm.update_status(_status(0))
    assert csm.latest_goal_status.status == GoalStatus.LOST


def test_comm_state_cancel_of_a_finished_goal_does_nothing():
    csm, cancels = _machine()
    result = type(ACTION().action_result)()
    result.header.stamp = Time(101, 0)
    result.status = GoalStatus(goal_id=GoalID(id=csm.action_goal.goal_id.id), status=GoalStatus.ABORTED)
    csm.update_result(result)
    assert csm.state == CommState.DONE
    ClientGoalHandle(csm).cancel()  # e.g. send_goal_and_wait timing out on a missed done
    assert csm.state == CommState.DONE and not cancels
    assert csm.latest_goal_status.status == GoalStatus.ABORTED
