"""``ActionClient``: goals sent on ``/x/goal``, each tracked by its ``CommState`` machine.

The machine follows actionlib's transition table from the server's status, feedback and result.
Deliberate fixes, same API otherwise:

- Feedback carries its goal's status: the client applies it before calling ``feedback_cb``, so
  ``active_cb`` always comes before the first feedback.
- Status, feedback and result arrive on separate topics and threads, so a status array the server
  sent before it had the goal can be handled after the goal's feedback: a goal is LOST only when
  an array stamped after the newest message that showed it leaves it out.
- ``ClientGoalHandle.cancel`` does nothing once the goal is done, waiting for its result, or
  being recalled or preempted (C++ actionlib's rule), so a late cancel never revives a goal.
- ``wait_for_server`` checks the server's endpoints in the graph (goal/cancel subscribers,
  result/feedback publishers of the node that sent the status), the Zenoh equivalent of rospy's
  connection checks.
"""

from __future__ import annotations

import threading
import time
import weakref
from collections.abc import Callable
from typing import Any

from hrc_bridge.actionlib.action_types import spec_types
from hrc_bridge.actionlib.common import (
    TERMINAL_STATUSES,
    caller_id,
    get_name_of_constant,
    is_shutdown,
    param,
    remap_name,
    timeout_secs,
)
from hrc_bridge.actionlib.exceptions import ActionException
from hrc_bridge.actionlib.goal_id_generator import next_goal_number
from hrc_bridge.msgs.actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from hrc_bridge.msgs.std_msgs.msg import Header
from hrc_bridge.transport.clock import Duration, Time, get_rostime
from hrc_bridge.transport.node import get_node
from hrc_bridge.transport.rosout import logerr, logwarn
from hrc_bridge.transport.topics import Publisher, Subscriber


class CommState:
    """The client's view of one goal's communication with the server."""

    WAITING_FOR_GOAL_ACK = 0
    PENDING = 1
    ACTIVE = 2
    WAITING_FOR_RESULT = 3
    WAITING_FOR_CANCEL_ACK = 4
    RECALLING = 5
    PREEMPTING = 6
    DONE = 7
    LOST = 8
    to_string: classmethod[Any, [int], str] = classmethod(get_name_of_constant)


class TerminalState:
    RECALLED = GoalStatus.RECALLED
    REJECTED = GoalStatus.REJECTED
    PREEMPTED = GoalStatus.PREEMPTED
    ABORTED = GoalStatus.ABORTED
    SUCCEEDED = GoalStatus.SUCCEEDED
    LOST = GoalStatus.LOST
    to_string: classmethod[Any, [int], str] = classmethod(get_name_of_constant)


class ClientGoalHandle:
    """The client side of one goal (from ``ActionClient.send_goal``)."""

    def __init__(self, comm_state_machine: CommStateMachine) -> None:
        self.comm_state_machine = comm_state_machine

    def __eq__(self, o: object) -> bool:
        return isinstance(o, ClientGoalHandle) and self.comm_state_machine == o.comm_state_machine

    def __ne__(self, o: object) -> bool:
        return not self.__eq__(o)

    def __hash__(self) -> int:
        return hash(self.comm_state_machine)

    def cancel(self) -> None:
        """Ask the server to cancel this goal (state WAITING_FOR_CANCEL_ACK).

        As C++ actionlib: ignored once the goal is done, has its result under way, or is being
        recalled or preempted already, so a late cancel never revives a finished goal.
        """
        with self.comm_state_machine.mutex:
            csm = self.comm_state_machine
            if csm.state in _NOT_CANCELLABLE:
                return
            csm.send_cancel_fn(GoalID(stamp=Time(0), id=csm.action_goal.goal_id.id))
            csm.transition_to(CommState.WAITING_FOR_CANCEL_ACK)

    def get_comm_state(self) -> int:
        return self.comm_state_machine.state

    def get_goal_status(self) -> int:
        return self.comm_state_machine.latest_goal_status.status

    def get_goal_status_text(self) -> str:
        return self.comm_state_machine.latest_goal_status.text

    def get_result(self) -> Any:
        """The ``<Name>Result`` of the goal, or ``None`` before one arrived."""
        result = self.comm_state_machine.latest_result
        return result.result if result is not None else None

    def get_terminal_state(self) -> int:
        with self.comm_state_machine.mutex:
            if self.comm_state_machine.state != CommState.DONE:
                logwarn(
                    f"Asking for the terminal state when we're in "
                    f"[{CommState.to_string(self.comm_state_machine.state)}]"
                )
            status = self.comm_state_machine.latest_goal_status.status
            if status in TERMINAL_STATUSES:
                return status
            logerr(f"Asking for a terminal state, but the goal status is {status}")
            return GoalStatus.LOST


#: comm states in which ``ClientGoalHandle.cancel`` does nothing
_NOT_CANCELLABLE = frozenset(
    {CommState.WAITING_FOR_RESULT, CommState.RECALLING, CommState.PREEMPTING, CommState.DONE}
)
NO_TRANSITION = -1
INVALID_TRANSITION = -2
_S, _C = GoalStatus, CommState
#: actionlib's table: (comm state, reported goal status) -> comm state(s) to pass through
_TRANSITIONS: dict[int, dict[int, Any]] = {
    _C.WAITING_FOR_GOAL_ACK: {
        _S.PENDING: _C.PENDING,
        _S.ACTIVE: _C.ACTIVE,
        _S.REJECTED: (_C.PENDING, _C.WAITING_FOR_RESULT),
        _S.RECALLING: (_C.PENDING, _C.RECALLING),
        _S.RECALLED: (_C.PENDING, _C.WAITING_FOR_RESULT),
        _S.PREEMPTED: (_C.ACTIVE, _C.PREEMPTING, _C.WAITING_FOR_RESULT),
        _S.SUCCEEDED: (_C.ACTIVE, _C.WAITING_FOR_RESULT),
        _S.ABORTED: (_C.ACTIVE, _C.WAITING_FOR_RESULT),
        _S.PREEMPTING: (_C.ACTIVE, _C.PREEMPTING),
    },
    _C.PENDING: {
        _S.PENDING: NO_TRANSITION,
        _S.ACTIVE: _C.ACTIVE,
        _S.REJECTED: _C.WAITING_FOR_RESULT,
        _S.RECALLING: _C.RECALLING,
        _S.RECALLED: (_C.RECALLING, _C.WAITING_FOR_RESULT),
        _S.PREEMPTED: (_C.ACTIVE, _C.PREEMPTING, _C.WAITING_FOR_RESULT),
        _S.SUCCEEDED: (_C.ACTIVE, _C.WAITING_FOR_RESULT),
        _S.ABORTED: (_C.ACTIVE, _C.WAITING_FOR_RESULT),
        _S.PREEMPTING: (_C.ACTIVE, _C.PREEMPTING),
    },
    _C.ACTIVE: {
        _S.PENDING: INVALID_TRANSITION,
        _S.ACTIVE: NO_TRANSITION,
        _S.REJECTED: INVALID_TRANSITION,
        _S.RECALLING: INVALID_TRANSITION,
        _S.RECALLED: INVALID_TRANSITION,
        _S.PREEMPTED: (_C.PREEMPTING, _C.WAITING_FOR_RESULT),
        _S.SUCCEEDED: _C.WAITING_FOR_RESULT,
        _S.ABORTED: _C.WAITING_FOR_RESULT,
        _S.PREEMPTING: _C.PREEMPTING,
    },
    _C.WAITING_FOR_RESULT: {
        _S.PENDING: INVALID_TRANSITION,
        _S.ACTIVE: NO_TRANSITION,
        _S.REJECTED: NO_TRANSITION,
        _S.RECALLING: INVALID_TRANSITION,
        _S.RECALLED: NO_TRANSITION,
        _S.PREEMPTED: NO_TRANSITION,
        _S.SUCCEEDED: NO_TRANSITION,
        _S.ABORTED: NO_TRANSITION,
        _S.PREEMPTING: INVALID_TRANSITION,
    },
    _C.WAITING_FOR_CANCEL_ACK: {
        _S.PENDING: NO_TRANSITION,
        _S.ACTIVE: NO_TRANSITION,
        _S.REJECTED: _C.WAITING_FOR_RESULT,
        _S.RECALLING: _C.RECALLING,
        _S.RECALLED: (_C.RECALLING, _C.WAITING_FOR_RESULT),
        _S.PREEMPTED: (_C.PREEMPTING, _C.WAITING_FOR_RESULT),
        _S.SUCCEEDED: (_C.PREEMPTING, _C.WAITING_FOR_RESULT),
        _S.ABORTED: (_C.PREEMPTING, _C.WAITING_FOR_RESULT),
        _S.PREEMPTING: _C.PREEMPTING,
    },
    _C.RECALLING: {
        _S.PENDING: INVALID_TRANSITION,
        _S.ACTIVE: INVALID_TRANSITION,
        _S.REJECTED: _C.WAITING_FOR_RESULT,
        _S.RECALLING: NO_TRANSITION,
        _S.RECALLED: _C.WAITING_FOR_RESULT,
        _S.PREEMPTED: (_C.PREEMPTING, _C.WAITING_FOR_RESULT),
        _S.SUCCEEDED: (_C.PREEMPTING, _C.WAITING_FOR_RESULT),
        _S.ABORTED: (_C.PREEMPTING, _C.WAITING_FOR_RESULT),
        _S.PREEMPTING: _C.PREEMPTING,
    },
    _C.PREEMPTING: {
        _S.PENDING: INVALID_TRANSITION,
        _S.ACTIVE: INVALID_TRANSITION,
        _S.REJECTED: INVALID_TRANSITION,
        _S.RECALLING: INVALID_TRANSITION,
        _S.RECALLED: INVALID_TRANSITION,
        _S.PREEMPTED: _C.WAITING_FOR_RESULT,
        _S.SUCCEEDED: _C.WAITING_FOR_RESULT,
        _S.ABORTED: _C.WAITING_FOR_RESULT,
        _S.PREEMPTING: NO_TRANSITION,
    },
    _C.DONE: {
        _S.PENDING: INVALID_TRANSITION,
        _S.ACTIVE: INVALID_TRANSITION,
        _S.REJECTED: NO_TRANSITION,
        _S.RECALLING: INVALID_TRANSITION,
        _S.RECALLED: NO_TRANSITION,
        _S.PREEMPTED: NO_TRANSITION,
        _S.SUCCEEDED: NO_TRANSITION,
        _S.ABORTED: NO_TRANSITION,
        _S.PREEMPTING: INVALID_TRANSITION,
    },
}


class CommStateMachine:
    """Tracks one goal from the server's status, feedback and result messages."""

    def __init__(
        self,
        action_goal: Any,
        transition_cb: Callable | None,
        feedback_cb: Callable | None,
        send_goal_fn: Callable,
        send_cancel_fn: Callable,
    ) -> None:
        self.action_goal = action_goal
        self.transition_cb = transition_cb
        self.feedback_cb = feedback_cb
        self.send_goal_fn = send_goal_fn
        self.send_cancel_fn = send_cancel_fn
        self.state = CommState.WAITING_FOR_GOAL_ACK
        self.mutex = threading.RLock()
        self.latest_goal_status = GoalStatus(status=GoalStatus.PENDING)
        self.latest_result: Any = None
        #: server stamp of the newest message that showed this goal (None: none arrived yet)
        self.seen_stamp: Any = None

    def __eq__(self, o: object) -> bool:
        return isinstance(o, CommStateMachine) and self.action_goal.goal_id.id == o.action_goal.goal_id.id

    def __hash__(self) -> int:
        return hash(self.action_goal.goal_id.id)

    def set_state(self, state: int) -> None:
        self.state = state

    def _saw_goal(self, stamp: Any) -> None:
        if self.seen_stamp is None or stamp > self.seen_stamp:
            self.seen_stamp = stamp

    def _forgotten_by(self, status_array: GoalStatusArray) -> bool:
        """Whether a status array without this goal means the server forgot it.

        Status, feedback and result travel on separate topics, each drained by its own thread, so
        an array the server published *before* it received the goal can be handled after the
        goal's feedback moved it on. Only an array the server stamped after the newest message
        that showed the goal says it forgot the goal (actionlib's LOST); before any such message
        nothing does (a goal still on its way is not lost). Unstamped arrays are taken at face
        value, as actionlib does.
        """
        stamp = status_array.header.stamp
        if self.seen_stamp is None:
            return False
        if stamp.is_zero() or self.seen_stamp.is_zero():
            return True
        return stamp > self.seen_stamp

    def update_status(self, status_array: GoalStatusArray, stamp: Any = None) -> None:
        """Apply the server's status of this goal; ``stamp``: when the server sent it (default:
        the array's stamp)."""
        with self.mutex:
            if self.state == CommState.DONE:
                return
            goal_id = self.action_goal.goal_id.id
            status = next((s for s in status_array.status_list if s.goal_id.id == goal_id), None)
            if status is None:
                if self.state not in (
                    CommState.WAITING_FOR_GOAL_ACK,
                    CommState.WAITING_FOR_RESULT,
                    CommState.DONE,
                ) and self._forgotten_by(status_array):
                    self.latest_goal_status.status = GoalStatus.LOST  # the server forgot the goal
                    self.transition_to(CommState.DONE)
                return
            self._saw_goal(status_array.header.stamp if stamp is None else stamp)
            self.latest_goal_status = status
            nxt = _TRANSITIONS[self.state].get(status.status)
            if nxt is None:
                logerr(f"Got an unknown status from the ActionServer: {status.status}")
            elif nxt == INVALID_TRANSITION:
                logerr(
                    f"Invalid goal status transition from {CommState.to_string(self.state)} to "
                    f"{GoalStatus.to_string(status.status)}"
                )
            elif nxt != NO_TRANSITION:
                for state in nxt if isinstance(nxt, tuple) else (nxt,):
                    self.transition_to(state)

    def transition_to(self, state: int) -> None:
        self.state = state
        if self.transition_cb:
            self.transition_cb(ClientGoalHandle(self))

    def update_result(self, action_result: Any) -> None:
        if self.action_goal.goal_id.id != action_result.status.goal_id.id:
            return
        with self.mutex:
            self.latest_goal_status = action_result.status
            self.latest_result = action_result
            if self.state == CommState.DONE:
                logerr("Got a result when we were already in the DONE state")
                return
            array = GoalStatusArray()
            array.status_list = [action_result.status]
            self.update_status(array, action_result.header.stamp)
            self.transition_to(CommState.DONE)

    def update_feedback(self, action_feedback: Any) -> None:
        if self.action_goal.goal_id.id != action_feedback.status.goal_id.id:
            return
        with self.mutex:
            if self.state == CommState.DONE:
                return
            # status and feedback travel on different topics; the status inside the feedback is
            # applied first, so a client never sees feedback for a goal it still thinks is pending
            array = GoalStatusArray()
            array.status_list = [action_feedback.status]
            self.update_status(array, action_feedback.header.stamp)
        if self.feedback_cb:
            self.feedback_cb(ClientGoalHandle(self), action_feedback.feedback)


class GoalManager:
    """The client's goals (weakly held: a goal nobody holds a handle to is forgotten)."""

    def __init__(self, ActionSpec: type) -> None:
        self.list_mutex = threading.RLock()
        self.statuses: list[weakref.ref] = []
        self.send_goal_fn: Callable | None = None
        self.cancel_fn: Callable | None = None
        self.ActionSpec = ActionSpec
        self.ActionGoal, self.ActionResult, self.ActionFeedback, _ = spec_types(ActionSpec)

    def _generate_id(self) -> GoalID:
        now = Time.now()
        return GoalID(id=f"{caller_id()}-{next_goal_number()}-{now.to_sec():.3f}", stamp=now)

    def register_send_goal_fn(self, fn: Callable) -> None:
        self.send_goal_fn = fn

    def register_cancel_fn(self, fn: Callable) -> None:
        self.cancel_fn = fn

    def init_goal(
        self, goal: Any, transition_cb: Callable | None = None, feedback_cb: Callable | None = None
    ) -> ClientGoalHandle:
        """Send ``goal`` and start tracking it.

        Raises:
            ActionException: the send and cancel functions are not registered yet.
        """
        send_goal_fn, cancel_fn = self.send_goal_fn, self.cancel_fn
        if send_goal_fn is None or cancel_fn is None:
            raise ActionException("GoalManager.init_goal before register_send_goal_fn and register_cancel_fn")
        action_goal = self.ActionGoal(header=Header(), goal_id=self._generate_id(), goal=goal)
        action_goal.header.stamp = get_rostime()
        csm = CommStateMachine(action_goal, transition_cb, feedback_cb, send_goal_fn, cancel_fn)
        with self.list_mutex:
            self.statuses.append(weakref.ref(csm))
        send_goal_fn(action_goal)
        return ClientGoalHandle(csm)

    def _live(self) -> list[CommStateMachine]:
        with self.list_mutex:
            self.statuses = [r for r in self.statuses if r() is not None]
            return [c for c in (r() for r in self.statuses) if c is not None]

    def update_statuses(self, status_array: GoalStatusArray) -> None:
        for csm in self._live():
            csm.update_status(status_array)

    def update_results(self, action_result: Any) -> None:
        for csm in self._live():
            csm.update_result(action_result)

    def update_feedbacks(self, action_feedback: Any) -> None:
        for csm in self._live():
            csm.update_feedback(action_feedback)


class ActionClient:
    """``ActionClient(ns, ActionSpec)``: sends goals on ``ns/goal``, tracks them from ``ns/status``..."""

    def __init__(self, ns: str, ActionSpec: type) -> None:
        self.ns = ns
        self.last_status_msg: GoalStatusArray | None = None
        self.ActionSpec = ActionSpec
        self.ActionGoal, self.ActionResult, self.ActionFeedback, _ = spec_types(ActionSpec)
        base = remap_name(ns)
        pub_queue = param("actionlib_client_pub_queue_size", 10)
        pub_queue = 10 if pub_queue < 0 else pub_queue
        self.pub_goal = Publisher(base + "/goal", self.ActionGoal, queue_size=pub_queue)
        self.pub_cancel = Publisher(base + "/cancel", GoalID, queue_size=pub_queue)
        self.manager = GoalManager(ActionSpec)
        self.manager.register_send_goal_fn(self.pub_goal.publish)
        self.manager.register_cancel_fn(self.pub_cancel.publish)
        sub_queue = param("actionlib_client_sub_queue_size", -1)
        sub_queue = None if sub_queue < 0 else sub_queue
        self.status_sub = Subscriber(
            base + "/status", GoalStatusArray, callback=self._status_cb, queue_size=sub_queue
        )
        self.result_sub = Subscriber(
            base + "/result", self.ActionResult, callback=self._result_cb, queue_size=sub_queue
        )
        self.feedback_sub = Subscriber(
            base + "/feedback", self.ActionFeedback, callback=self._feedback_cb, queue_size=sub_queue
        )

    def stop(self) -> None:
        for endpoint in (self.pub_goal, self.pub_cancel, self.status_sub, self.result_sub, self.feedback_sub):
            endpoint.unregister()

    def send_goal(
        self, goal: Any, transition_cb: Callable | None = None, feedback_cb: Callable | None = None
    ) -> ClientGoalHandle:
        return self.manager.init_goal(goal, transition_cb, feedback_cb)

    def cancel_all_goals(self) -> None:
        self.pub_cancel.publish(GoalID(stamp=Time.from_sec(0.0), id=""))

    def cancel_goals_at_and_before_time(self, time: Any) -> None:
        self.pub_cancel.publish(GoalID(stamp=time, id=""))

    def wait_for_action_server_to_start(self, timeout: Any = None) -> bool:
        return self.wait_for_server(timeout or Duration(0.0))

    def _server_connected(self, server: str) -> bool:
        graph = get_node().graph
        name = self.pub_goal.resolved_name.rsplit("/", 1)[0]

        def has(kind: str, topic: str) -> bool:
            return any(t.node == server for t in graph.find(kind, f"{name}/{topic}"))

        return has("sub", "goal") and has("sub", "cancel") and has("pub", "result") and has("pub", "feedback")

    def wait_for_server(self, timeout: Any = None) -> bool:
        """Block until a server answers on the five topics; ``timeout`` 0 (default) waits for ever."""
        limit = timeout_secs(timeout if timeout is not None else 0.0)
        deadline = time.monotonic() + limit
        while not is_shutdown():
            status = self.last_status_msg
            if status is not None:
                header = getattr(status, "_connection_header", None) or {}
                server = header.get("callerid", "")
                if server and self._server_connected(server):
                    return True
            if limit and time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return False

    def _status_cb(self, msg: GoalStatusArray) -> None:
        self.last_status_msg = msg
        self.manager.update_statuses(msg)

    def _result_cb(self, msg: Any) -> None:
        self.manager.update_results(msg)

    def _feedback_cb(self, msg: Any) -> None:
        self.manager.update_feedbacks(msg)
