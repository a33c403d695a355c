"""``SimpleActionServer``: one goal at a time; a newer goal preempts the current one.

``execute_cb`` runs on a daemon thread that ends with the node (rospy's joins in ``__del__`` and
can keep a process alive).
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable
from typing import Any

from hrc_bridge.actionlib.action_server import ActionServer
from hrc_bridge.actionlib.common import is_shutdown
from hrc_bridge.actionlib.server_goal_handle import ServerGoalHandle
from hrc_bridge.msgs.actionlib_msgs.msg import GoalStatus
from hrc_bridge.transport.rosout import logerr, logwarn


class SimpleActionServer:
    """One goal at a time: a new goal preempts the current one (``execute_cb`` runs on its own thread)."""

    def __init__(
        self,
        name: str,
        ActionSpec: type,
        execute_cb: Callable[[Any], Any] | None = None,
        auto_start: bool = True,
    ) -> None:
        self.new_goal = False
        self.preempt_request = False
        self.new_goal_preempt_request = False
        self.execute_callback = execute_cb
        self.goal_callback: Callable[[], Any] | None = None
        self.preempt_callback: Callable[[], Any] | None = None
        self.need_to_terminate = False
        # the ActionServer calls us holding its lock: take self.lock only after action_server.lock
        self.lock = threading.RLock()
        self.execute_condition = threading.Condition(self.lock)
        self.current_goal = ServerGoalHandle()
        self.next_goal = ServerGoalHandle()
        self.execute_thread: threading.Thread | None = None
        if execute_cb is not None:
            self.execute_thread = threading.Thread(
                target=self.executeLoop, name=f"hrc-action{name}", daemon=True
            )
            self.execute_thread.start()
        self.action_server = ActionServer(
            name, ActionSpec, self.internal_goal_callback, self.internal_preempt_callback, auto_start
        )

    def accept_new_goal(self) -> Any:
        """Accept the pending goal (preempting the current one); returns the goal message."""
        with self.action_server.lock, self.lock:
            if not self.new_goal or not self.next_goal.get_goal():
                logerr("Attempting to accept the next goal when a new goal is not available")
                return None
            if self.is_active() and self.current_goal.get_goal() and self.current_goal != self.next_goal:
                self.current_goal.set_canceled(
                    None,
                    "This goal was canceled because another goal was received by the simple action server",
                )
            self.current_goal = self.next_goal
            self.new_goal = False
            self.preempt_request = self.new_goal_preempt_request
            self.new_goal_preempt_request = False
            self.current_goal.set_accepted("This goal has been accepted by the simple action server")
            return self.current_goal.get_goal()

    def is_new_goal_available(self) -> bool:
        return self.new_goal

    def is_preempt_requested(self) -> bool:
        return self.preempt_request

    def is_active(self) -> bool:
        if not self.current_goal.get_goal():
            return False
        return self.current_goal.get_goal_status().status in (GoalStatus.ACTIVE, GoalStatus.PREEMPTING)

    def set_succeeded(self, result: Any = None, text: str = "") -> None:
        with self.action_server.lock, self.lock:
            self.current_goal.set_succeeded(result if result is not None else self.get_default_result(), text)

    def set_aborted(self, result: Any = None, text: str = "") -> None:
        with self.action_server.lock, self.lock:
            self.current_goal.set_aborted(result if result is not None else self.get_default_result(), text)

    def set_preempted(self, result: Any = None, text: str = "") -> None:
        with self.action_server.lock, self.lock:
            self.current_goal.set_canceled(result if result is not None else self.get_default_result(), text)

    def publish_feedback(self, feedback: Any) -> None:
        self.current_goal.publish_feedback(feedback)

    def get_default_result(self) -> Any:
        return self.action_server.ActionResultType()

    def register_goal_callback(self, cb: Callable[[], Any]) -> None:
        if self.execute_callback:
            logwarn(
                "Cannot call SimpleActionServer.register_goal_callback() because an executeCallback "
                "exists. Not going to register it."
            )
        else:
            self.goal_callback = cb

    def register_preempt_callback(self, cb: Callable[[], Any]) -> None:
        self.preempt_callback = cb

    def start(self) -> None:
        self.action_server.start()

    def internal_goal_callback(self, goal: ServerGoalHandle) -> None:
        with self.execute_condition:
            stamp = goal.get_goal_id().stamp
            newer_than_current = (
                not self.current_goal.get_goal() or stamp >= self.current_goal.get_goal_id().stamp
            )
            newer_than_next = not self.next_goal.get_goal() or stamp >= self.next_goal.get_goal_id().stamp
            if not (newer_than_current and newer_than_next):
                goal.set_canceled(
                    None,
                    "This goal was canceled because another goal was received by the simple action server",
                )
                return
            if self.next_goal.get_goal() and (
                not self.current_goal.get_goal() or self.next_goal != self.current_goal
            ):
                self.next_goal.set_canceled(
                    None,
                    "This goal was canceled because another goal was received by the simple action server",
                )
            self.next_goal = goal
            self.new_goal = True
            self.new_goal_preempt_request = False
            try:
                if self.is_active():
                    self.preempt_request = True
                    if self.preempt_callback:
                        self.preempt_callback()
                if self.goal_callback:
                    self.goal_callback()
            except Exception as exc:  # a user callback must not break the server
                logerr(f"SimpleActionServer.internal_goal_callback - exception {exc}")
            self.execute_condition.notify()

    def internal_preempt_callback(self, preempt: ServerGoalHandle) -> None:
        with self.lock:
            if preempt == self.current_goal:
                self.preempt_request = True
                if self.preempt_callback:
                    self.preempt_callback()
            elif preempt == self.next_goal:
                self.new_goal_preempt_request = True

    def executeLoop(self) -> None:
        """Run ``execute_cb`` for each accepted goal until the node shuts down."""
        execute = self.execute_callback
        if execute is None:  # no execute callback: the user's goal callback accepts goals
            return
        while not is_shutdown() and not self.need_to_terminate:
            if self.is_active():
                logerr("Should never reach this code with an active goal")
                return
            if self.is_new_goal_available():
                goal = self.accept_new_goal()
                try:
                    execute(goal)
                    if self.is_active():
                        logwarn(
                            "Your executeCallback did not set the goal to a terminal status.  This is a "
                            "bug in your ActionServer implementation. Fix your code!  For now, the "
                            "ActionServer will set this goal to aborted"
                        )
                        self.set_aborted(None, "No terminal state was set.")
                except Exception as exc:  # the goal aborts, the server lives on
                    logerr(f"Exception in your execute callback: {exc}\n{traceback.format_exc()}")
                    self.set_aborted(None, f"Exception in execute callback: {exc}")
            with self.execute_condition:
                if not self.new_goal:
                    self.execute_condition.wait(0.1)

    def stop(self) -> None:
        """Stop executing goals and withdraw the topics."""
        self.need_to_terminate = True
        with self.execute_condition:
            self.execute_condition.notify()
        self.action_server.stop()
