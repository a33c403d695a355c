"""The server side of one goal: the user moves it through actionlib's server states."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

from hrc_bridge.actionlib.common import TERMINAL_STATUSES
from hrc_bridge.actionlib.exceptions import ActionException
from hrc_bridge.actionlib.status_tracker import StatusTracker
from hrc_bridge.msgs.actionlib_msgs.msg import GoalID, GoalStatus
from hrc_bridge.transport.clock import Time
from hrc_bridge.transport.rosout import logerr

if TYPE_CHECKING:
    from hrc_bridge.actionlib.action_server import ActionServer


class ServerGoalHandle:
    """The server side of one goal: the user triggers its transitions (accept, succeed, ...)."""

    def __init__(
        self,
        status_tracker: StatusTracker | None = None,
        action_server: ActionServer | None = None,
        handle_tracker: Any = None,
    ) -> None:
        self.status_tracker = status_tracker
        self.action_server = action_server
        self.handle_tracker = handle_tracker
        self.goal = status_tracker.goal if status_tracker else None

    def _bound(self) -> tuple[ActionServer, StatusTracker] | None:
        """The server and status tracker of a handle that holds a goal; ``None`` for an empty handle."""
        if not self.goal or self.action_server is None or self.status_tracker is None:
            return None
        return self.action_server, self.status_tracker

    def get_default_result(self) -> Any:
        """A default-constructed ``<Name>Result``.

        Raises:
            ActionException: the handle belongs to no action server.
        """
        if self.action_server is None:
            raise ActionException("get_default_result on a ServerGoalHandle of no action server")
        return self.action_server.ActionResultType()

    def _transition(
        self, allowed: Iterable[int], to: Callable[[int], int], text: str, result: Any, what: str
    ) -> None:
        """Move to ``to(status)`` if the status is in ``allowed``; publish status (and result if terminal)."""
        bound = self._bound()
        if bound is None:
            logerr("Attempt to set status on an uninitialized ServerGoalHandle")
            return
        server, tracker = bound
        with server.lock:
            status = tracker.status.status
            if status not in allowed:
                logerr(
                    f"To transition to {what} state, the goal must be in a "
                    f"{' or '.join(GoalStatus.to_string(s) for s in allowed)} state, "
                    f"it is currently in state: {status}"
                )
                return
            new = to(status)
            tracker.status.status = new
            tracker.status.text = text
            if new in TERMINAL_STATUSES:
                tracker.handle_destruction_time = Time.now()
                server.publish_result(
                    tracker.status, result if result is not None else server.ActionResultType()
                )
            else:
                server.publish_status()

    def set_accepted(self, text: str = "") -> None:
        """PENDING -> ACTIVE, or RECALLING -> PREEMPTING (a cancel came before the accept)."""
        self._transition(
            (GoalStatus.PENDING, GoalStatus.RECALLING),
            lambda s: GoalStatus.ACTIVE if s == GoalStatus.PENDING else GoalStatus.PREEMPTING,
            text,
            None,
            "an active",
        )

    def set_canceled(self, result: Any = None, text: str = "") -> None:
        """PENDING/RECALLING -> RECALLED, ACTIVE/PREEMPTING -> PREEMPTED."""
        self._transition(
            (GoalStatus.PENDING, GoalStatus.RECALLING, GoalStatus.ACTIVE, GoalStatus.PREEMPTING),
            lambda s: (
                GoalStatus.RECALLED
                if s in (GoalStatus.PENDING, GoalStatus.RECALLING)
                else GoalStatus.PREEMPTED
            ),
            text,
            result,
            "a cancelled",
        )

    def set_rejected(self, result: Any = None, text: str = "") -> None:
        self._transition(
            (GoalStatus.PENDING, GoalStatus.RECALLING),
            lambda s: GoalStatus.REJECTED,
            text,
            result,
            "a rejected",
        )

    def set_aborted(self, result: Any = None, text: str = "") -> None:
        self._transition(
            (GoalStatus.PREEMPTING, GoalStatus.ACTIVE),
            lambda s: GoalStatus.ABORTED,
            text,
            result,
            "an aborted",
        )

    def set_succeeded(self, result: Any = None, text: str = "") -> None:
        self._transition(
            (GoalStatus.PREEMPTING, GoalStatus.ACTIVE),
            lambda s: GoalStatus.SUCCEEDED,
            text,
            result,
            "a succeeded",
        )

    def publish_feedback(self, feedback: Any) -> None:
        bound = self._bound()
        if bound is None:
            logerr("Attempt to publish feedback on an uninitialized ServerGoalHandle")
            return
        server, tracker = bound
        with server.lock:
            server.publish_feedback(tracker.status, feedback)

    def get_goal(self) -> Any:
        """The goal message (the ``<Name>Goal``), or ``None`` for an empty handle."""
        return self.goal.goal if self.goal else None

    def get_goal_id(self) -> GoalID:
        bound = self._bound()
        if bound is None:
            logerr("Attempt to get a goal id on an uninitialized ServerGoalHandle")
            return GoalID()
        server, tracker = bound
        with server.lock:
            return tracker.status.goal_id

    def get_goal_status(self) -> GoalStatus:
        bound = self._bound()
        if bound is None:
            logerr("Attempt to get goal status on an uninitialized ServerGoalHandle")
            return GoalStatus()
        server, tracker = bound
        with server.lock:
            return tracker.status

    def set_cancel_requested(self) -> bool:
        """PENDING -> RECALLING, ACTIVE -> PREEMPTING; True if the user's cancel callback should run."""
        bound = self._bound()
        if bound is None:
            return False
        server, tracker = bound
        with server.lock:
            status = tracker.status.status
            nxt = {GoalStatus.PENDING: GoalStatus.RECALLING, GoalStatus.ACTIVE: GoalStatus.PREEMPTING}.get(
                status
            )
            if nxt is None:
                return False
            tracker.status.status = nxt
            server.publish_status()
            return True

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ServerGoalHandle) or not self.goal or not other.goal:
            return False
        return self.get_goal_id().id == other.get_goal_id().id

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    def __hash__(self) -> int:
        return hash(self.get_goal_id().id)
