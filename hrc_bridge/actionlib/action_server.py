"""``ActionServer``: the five topics of an action, server side, with goals as handles.

``/x/goal`` and ``/x/cancel`` are subscribed; ``/x/status`` (latched, at
``actionlib_status_frequency``, 5 Hz, and on every transition), ``/x/feedback`` and ``/x/result``
published. ``stop()`` works with ``actionlib_status_frequency`` 0 (rospy's raises
``AttributeError``).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from hrc_bridge.actionlib.action_types import spec_types
from hrc_bridge.actionlib.common import has_param, is_shutdown, param, remap_name, search_param
from hrc_bridge.actionlib.server_goal_handle import ServerGoalHandle
from hrc_bridge.actionlib.status_tracker import StatusTracker
from hrc_bridge.msgs.actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from hrc_bridge.transport.clock import Duration, Time, Timer
from hrc_bridge.transport.rosout import logwarn
from hrc_bridge.transport.topics import Publisher, Subscriber


def nop_cb(goal_handle: Any) -> None:
    return None


class ActionServer:
    """``ActionServer(ns, ActionSpec, goal_cb, cancel_cb=nop, auto_start=True)``: goals as handles."""

    def __init__(
        self,
        ns: str,
        ActionSpec: type,
        goal_cb: Callable[[ServerGoalHandle], Any],
        cancel_cb: Callable[[ServerGoalHandle], Any] = nop_cb,
        auto_start: bool = True,
    ) -> None:
        self.ns = ns
        self.ActionSpec = ActionSpec
        self.ActionGoal, self.ActionResult, self.ActionFeedback, self.ActionResultType = spec_types(
            ActionSpec
        )
        self.goal_sub: Subscriber | None = None
        self.cancel_sub: Subscriber | None = None
        self.status_pub: Publisher | None = None
        self.result_pub: Publisher | None = None
        self.feedback_pub: Publisher | None = None
        self.lock = threading.RLock()
        self.status_timer: Timer | None = None
        self.status_list: list[StatusTracker] = []
        self.last_cancel = Time()
        self.status_list_timeout = Duration(5.0)
        self.status_frequency = 5.0
        self.goal_callback = goal_cb
        self.cancel_callback = cancel_cb
        self.auto_start = auto_start
        self.started = False
        if auto_start:
            logwarn(
                "You've passed in true for auto_start to the python action server, you should "
                "always pass in false to avoid race conditions."
            )
            self.start()

    def register_goal_callback(self, cb: Callable[[ServerGoalHandle], Any]) -> None:
        self.goal_callback = cb

    def register_cancel_callback(self, cancel_cb: Callable[[ServerGoalHandle], Any]) -> None:
        self.cancel_callback = cancel_cb

    def start(self) -> None:
        with self.lock:
            self.initialize()
            self.started = True
            self.publish_status()

    def stop(self) -> None:
        """Withdraw the five topics (the server must not be processing goals)."""
        with self.lock:
            self.started = False
            if self.status_timer is not None:
                self.status_timer.shutdown()
            for endpoint in (
                self.goal_sub,
                self.cancel_sub,
                self.status_pub,
                self.feedback_pub,
                self.result_pub,
            ):
                if endpoint is not None:
                    endpoint.unregister()

    def initialize(self) -> None:
        """Create the publishers, subscribers and status timer (``start`` calls it)."""
        ns = remap_name(self.ns)
        pub_queue = param("actionlib_server_pub_queue_size", 50)
        pub_queue = 50 if pub_queue < 0 else pub_queue
        self.status_pub = Publisher(ns + "/status", GoalStatusArray, latch=True, queue_size=pub_queue)
        self.result_pub = Publisher(ns + "/result", self.ActionResult, queue_size=pub_queue)
        self.feedback_pub = Publisher(ns + "/feedback", self.ActionFeedback, queue_size=pub_queue)
        sub_queue = param("actionlib_server_sub_queue_size", -1)
        sub_queue = None if sub_queue < 0 else sub_queue
        self.goal_sub = Subscriber(
            ns + "/goal", self.ActionGoal, callback=self.internal_goal_callback, queue_size=sub_queue
        )
        self.cancel_sub = Subscriber(
            ns + "/cancel", GoalID, callback=self.internal_cancel_callback, queue_size=sub_queue
        )
        if has_param(ns + "/status_frequency"):
            self.status_frequency = param(ns + "/status_frequency", 5.0)
            logwarn(
                "You're using the deprecated status_frequency parameter, please switch to "
                "actionlib_status_frequency."
            )
        else:
            found = search_param("actionlib_status_frequency")
            self.status_frequency = 5.0 if found is None else param(found, 5.0)
        self.status_list_timeout = Duration(float(param(ns + "/status_list_timeout", 5.0)))
        if self.status_frequency > 0.0:
            self.status_timer = Timer(
                Duration(1.0 / self.status_frequency), self.publish_status_async
            )

    def publish_result(self, status: GoalStatus, result: Any) -> None:
        with self.lock:
            ar = self.ActionResult()
            ar.header.stamp = Time.now()
            ar.status = status
            ar.result = result
            if not is_shutdown() and self.result_pub is not None:
                self.result_pub.publish(ar)
            self.publish_status()

    def publish_feedback(self, status: GoalStatus, feedback: Any) -> None:
        with self.lock:
            af = self.ActionFeedback()
            af.header.stamp = Time.now()
            af.status = status
            af.feedback = feedback
            if not is_shutdown() and self.feedback_pub is not None:
                self.feedback_pub.publish(af)

    def internal_cancel_callback(self, goal_id: GoalID) -> None:
        """A cancel: empty id and zero stamp cancels all; a stamp cancels every goal up to it."""
        with self.lock:
            if not self.started:
                return
            zero = Time()
            found = False
            for st in list(self.status_list):
                cancel_all = goal_id.id == "" and goal_id.stamp == zero
                this_one = goal_id.id == st.status.goal_id.id
                before_stamp = goal_id.stamp != zero and st.status.goal_id.stamp <= goal_id.stamp
                if not (cancel_all or this_one or before_stamp):
                    continue
                found = found or this_one
                if st.handle_tracker is None:
                    st.handle_tracker = True
                    st.handle_destruction_time = Time.now()
                gh = ServerGoalHandle(st, self, st.handle_tracker)
                if gh.set_cancel_requested():
                    self.cancel_callback(gh)
            if goal_id.id != "" and not found:
                # the cancel overtook its goal: remember it, the goal will be recalled on arrival
                tracker = StatusTracker(goal_id, GoalStatus.RECALLING)
                tracker.handle_destruction_time = Time.now()
                self.status_list.append(tracker)
            if goal_id.stamp > self.last_cancel:
                self.last_cancel = goal_id.stamp

    def internal_goal_callback(self, goal: Any) -> None:
        with self.lock:
            if not self.started:
                return
            for st in self.status_list:
                if goal.goal_id.id == st.status.goal_id.id:
                    if st.status.status == GoalStatus.RECALLING:
                        st.status.status = GoalStatus.RECALLED
                        self.publish_result(st.status, self.ActionResultType())
                    if st.handle_tracker is None:
                        st.handle_destruction_time = Time.now()
                    return  # a duplicate: no user callback, no second entry
            st = StatusTracker(None, None, goal)
            self.status_list.append(st)
            st.handle_tracker = True
            gh = ServerGoalHandle(st, self, st.handle_tracker)
            if goal.goal_id.stamp != Time() and goal.goal_id.stamp <= self.last_cancel:
                gh.set_canceled(
                    None,
                    "This goal handle was canceled by the action server because its "
                    "timestamp is before the timestamp of the last cancel request",
                )
            else:
                self.goal_callback(gh)

    def publish_status_async(self, event: Any = None) -> None:
        with self.lock:
            if self.started:
                self.publish_status()

    def publish_status(self) -> None:
        """Publish every tracked goal's status, dropping terminal ones older than the list timeout."""
        with self.lock:
            now = Time.now()
            zero = Time()
            self.status_list = [
                st
                for st in self.status_list
                if st.handle_destruction_time == zero
                or st.handle_destruction_time + self.status_list_timeout >= now
            ]
            array = GoalStatusArray()
            array.status_list = [st.status for st in self.status_list]
            array.header.stamp = now
            if not is_shutdown() and self.status_pub is not None:
                self.status_pub.publish(array)
