"""The server's record of one goal: its status, and when its handle was let go."""

from __future__ import annotations

from typing import Any

from hrc_bridge.actionlib.goal_id_generator import GoalIDGenerator
from hrc_bridge.msgs.actionlib_msgs.msg import GoalID, GoalStatus
from hrc_bridge.transport.clock import Time


class StatusTracker:
    """The status of one goal the server knows (from a goal, or from a cancel that came first)."""

    def __init__(self, goal_id: GoalID | None = None, status: int | None = None, goal: Any = None) -> None:
        self.goal = None
        self.handle_tracker: Any = None
        self.status = GoalStatus()
        self.handle_destruction_time = Time()
        if goal_id is not None:
            self.status.goal_id = goal_id
            self.status.status = status
        else:
            self.goal = goal
            self.status.goal_id = goal.goal_id
            self.status.status = GoalStatus.PENDING
            if self.status.goal_id.id == "":
                self.status.goal_id = GoalIDGenerator().generate_ID()
            if self.status.goal_id.stamp == Time():
                self.status.goal_id.stamp = Time.now()
