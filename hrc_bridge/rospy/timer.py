"""``rospy.timer``: ``Rate``, ``sleep``, ``Timer`` and ``TimerEvent``."""

from __future__ import annotations

from hrc_bridge.transport.clock import Rate, Timer, TimerEvent, sleep

__all__ = ["Rate", "Timer", "TimerEvent", "sleep"]
