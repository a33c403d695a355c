"""``rospy.rostime``: ``Time``, ``Duration`` and the clock queries of rospy's module.

``Time.now()`` and ``get_rostime()`` read the node's clock (wall time, or ``/clock`` with
``/use_sim_time``: see :mod:`hrc_bridge.transport.clock`). rospy's initialisation flag is kept
for programs and tests that set it: ``Time.now()`` works either way here.
"""

from __future__ import annotations

import threading
import time

from hrc_bridge.transport.clock import Duration, Time, get_rostime, get_time
from hrc_bridge.transport.node import default_node

__all__ = ["Duration", "Time", "get_rostime", "get_rostime_cond", "get_time", "is_rostime_initialized",
           "is_wallclock", "set_rostime_initialized", "switch_to_wallclock", "wallsleep"]

_initialized = False
_cond = threading.Condition()


def is_rostime_initialized() -> bool:
    """True once a node runs (or :func:`set_rostime_initialized` said so)."""
    return _initialized or default_node() is not None


def set_rostime_initialized(val: bool) -> None:
    global _initialized
    _initialized = bool(val)


def is_wallclock() -> bool:
    """True unless the node runs on simulated time (``/use_sim_time``)."""
    node = default_node()
    return node is None or not node.clock.use_sim_time


def switch_to_wallclock() -> None:
    """rospy's hook for nodes without a master: time here is wall time unless sim time is on."""


def get_rostime_cond() -> threading.Condition:
    """A condition notified on clock changes (rospy's internal; kept for code that waits on it)."""
    return _cond


def wallsleep(duration: float | Duration) -> None:
    """Sleep ``duration`` seconds of wall time, whatever the ROS clock."""
    secs = duration.to_sec() if hasattr(duration, "to_sec") else float(duration)
    if secs > 0:
        time.sleep(secs)
