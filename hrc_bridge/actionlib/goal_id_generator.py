"""Goal ids: ``<node>-<n>-<secs>.<nsecs>``, unique within a process (actionlib's format)."""

from __future__ import annotations

import itertools

from hrc_bridge.actionlib.common import caller_id
from hrc_bridge.msgs.actionlib_msgs.msg import GoalID
from hrc_bridge.transport.clock import Time

_goal_count = itertools.count(1)


def next_goal_number() -> int:
    """The process's next goal number (one thread-safe counter for servers and clients)."""
    return next(_goal_count)


class GoalIDGenerator:
    """Unique goal ids for a node (default: the ``init_node`` node)."""

    def __init__(self, name: str | None = None) -> None:
        self.name = name if name is not None else caller_id()

    def set_name(self, name: str) -> None:
        self.name = name

    def generate_ID(self) -> GoalID:
        now = Time.now()
        return GoalID(stamp=now, id=f"{self.name}-{next_goal_number()}-{now.secs}.{now.nsecs}")
