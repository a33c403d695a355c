"""``SimpleActionClient``: one goal at a time, ``send_goal`` / ``wait_for_result`` / ``get_state``.

``done_cb`` runs after the goal is marked DONE, so a ``done_cb`` that sends the next goal is not
overwritten back to DONE (rospy's ordering loses that goal's state); a goal is tracked before any
of its transitions can arrive.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from hrc_bridge.actionlib.action_client import ActionClient, ClientGoalHandle, CommState
from hrc_bridge.actionlib.common import get_name_of_constant, is_shutdown, timeout_secs
from hrc_bridge.msgs.actionlib_msgs.msg import GoalStatus
from hrc_bridge.transport.clock import Duration
from hrc_bridge.transport.rosout import logerr


class SimpleGoalState:
    PENDING = 0
    ACTIVE = 1
    DONE = 2
    to_string: classmethod[Any, [int], str] = classmethod(get_name_of_constant)


class SimpleActionClient:
    """One goal at a time: ``send_goal``, ``wait_for_result``, ``get_state``, ``get_result``."""

    def __init__(self, ns: str, ActionSpec: type) -> None:
        self.action_client = ActionClient(ns, ActionSpec)
        self.simple_state = SimpleGoalState.DONE
        self.gh: ClientGoalHandle | None = None
        self.done_cb: Callable | None = None
        self.active_cb: Callable | None = None
        self.feedback_cb: Callable | None = None
        self.done_condition = threading.Condition()
        #: held while a goal is sent, so its first transitions (they may come before
        #: ``send_goal`` returns) find it tracked
        self._tracking = threading.RLock()

    def wait_for_server(self, timeout: Any = None) -> bool:
        """True once the server is connected; False after ``timeout`` (0 or None: wait for ever)."""
        return self.action_client.wait_for_server(timeout if timeout is not None else Duration())

    def send_goal(
        self,
        goal: Any,
        done_cb: Callable | None = None,
        active_cb: Callable | None = None,
        feedback_cb: Callable | None = None,
    ) -> None:
        """Send ``goal``, forgetting (not cancelling) any previous one."""
        with self._tracking:
            self.stop_tracking_goal()
            self.done_cb = done_cb
            self.active_cb = active_cb
            self.feedback_cb = feedback_cb
            self.simple_state = SimpleGoalState.PENDING
            self.gh = self.action_client.send_goal(goal, self._handle_transition, self._handle_feedback)

    def send_goal_and_wait(self, goal: Any, execute_timeout: Any = None, preempt_timeout: Any = None) -> int:
        """Send, wait up to ``execute_timeout``, cancel and wait ``preempt_timeout`` if needed; the state."""
        self.send_goal(goal)
        if not self.wait_for_result(execute_timeout):
            self.cancel_goal()
            self.wait_for_result(preempt_timeout)
        return self.get_state()

    def wait_for_result(self, timeout: Any = None) -> bool:
        """True once the goal is done; False after ``timeout`` (0 or None: wait for ever) or shutdown."""
        if not self.gh:
            logerr("Called wait_for_result when no goal exists")
            return False
        limit = timeout_secs(timeout)
        deadline = time.monotonic() + limit
        with self.done_condition:
            while not is_shutdown() and self.simple_state != SimpleGoalState.DONE:
                left = 0.1 if not limit else min(0.1, deadline - time.monotonic())
                if left <= 0:
                    break
                self.done_condition.wait(left)
        return self.simple_state == SimpleGoalState.DONE

    def get_result(self) -> Any:
        if not self.gh:
            logerr("Called get_result when no goal is running")
            return None
        return self.gh.get_result()

    def get_state(self) -> int:
        """PENDING, ACTIVE or a terminal GoalStatus (RECALLING reads PENDING, PREEMPTING ACTIVE)."""
        if not self.gh:
            return GoalStatus.LOST
        status = self.gh.get_goal_status()
        if status == GoalStatus.RECALLING:
            return GoalStatus.PENDING
        if status == GoalStatus.PREEMPTING:
            return GoalStatus.ACTIVE
        return status

    def get_goal_status_text(self) -> str:
        if not self.gh:
            logerr("Called get_goal_status_text when no goal is running")
            return "ERROR: Called get_goal_status_text when no goal is running"
        return self.gh.get_goal_status_text()

    def cancel_all_goals(self) -> None:
        self.action_client.cancel_all_goals()

    def cancel_goals_at_and_before_time(self, time: Any) -> None:
        self.action_client.cancel_goals_at_and_before_time(time)

    def cancel_goal(self) -> None:
        if self.gh:
            self.gh.cancel()

    def stop_tracking_goal(self) -> None:
        self.gh = None

    def _handle_transition(self, gh: ClientGoalHandle) -> None:
        with self._tracking:  # a goal being sent is tracked once send_goal has stored its handle
            tracked = gh == self.gh
        if not tracked:
            return  # a goal we stopped tracking (send_goal replaced it): not an error for us
        comm_state = gh.get_comm_state()
        if comm_state in (CommState.ACTIVE, CommState.PREEMPTING):
            if self.simple_state == SimpleGoalState.PENDING:
                self.simple_state = SimpleGoalState.ACTIVE
                if self.active_cb:
                    self.active_cb()
        elif comm_state == CommState.DONE and self.simple_state != SimpleGoalState.DONE:
            with self.done_condition:
                self.simple_state = SimpleGoalState.DONE
                self.done_condition.notify_all()
            if self.done_cb:
                self.done_cb(gh.get_goal_status(), gh.get_result())

    def _handle_feedback(self, gh: ClientGoalHandle, feedback: Any) -> None:
        with self._tracking:
            tracked = self.gh is not None and gh == self.gh
        if tracked and self.feedback_cb:
            self.feedback_cb(feedback)
