"""ROS time: wall clock or simulated (``/use_sim_time`` + ``/clock``), ``Rate``, ``sleep``, ``Timer``.

Exactly as ROS 1: a node reads ``/use_sim_time`` when it starts; if true its time is the last
``rosgraph_msgs/Clock`` received on ``/clock`` (zero until the first one), sleeps wait for that
clock to advance, and a clock that jumps backwards interrupts sleeps with
``ROSTimeMovedBackwardsException`` (``Rate(reset=True)`` restarts instead). Every sleep also ends
with ``ROSInterruptException`` when the node shuts down.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from hrc_bridge import msg as _msg
from hrc_bridge.transport.endpoint import Endpoint
from hrc_bridge.transport.exceptions import ROSInterruptException, ROSTimeMovedBackwardsException
from hrc_bridge.transport.registration import default_node
from hrc_bridge.transport.topics import Subscriber

if TYPE_CHECKING:  # typing only: node is built on this module
    from hrc_bridge.transport.node import Node


class Time(_msg.Time):
    """``rospy.Time``: genpy's Time plus ``now()`` (ROS time of the current node).

    A subclass, as in rospy: equal to (and serialized like) ``hrc_bridge.msg.Time`` of the same
    value, but printed ``rospy.Time[nsecs]`` like rospy's own.
    """

    __slots__ = ()

    def __repr__(self) -> str:
        return f"rospy.Time[{self.to_nsec()}]"

    @classmethod
    def now(cls) -> Time:
        t = get_rostime()
        return cls(t.secs, t.nsecs)

    @classmethod
    def from_seconds(cls, float_secs: float) -> Time:
        return cls.from_sec(float_secs)


class Duration(_msg.Duration):
    """``rospy.Duration``: genpy's Duration printed ``rospy.Duration[nsecs]`` (rospy's subclass)."""

    __slots__ = ()

    def __repr__(self) -> str:
        return f"rospy.Duration[{self.to_nsec()}]"


def _to_sec(d: Any) -> float:
    return d.to_sec() if hasattr(d, "to_sec") else float(d)


class Clock:
    """The time source of one node: wall time, or with ``use_sim_time`` the last ``/clock``
    message (its subscription is an endpoint of ``node``, which stays with it on adoption)."""

    def __init__(self, node: Node, use_sim_time: bool = False) -> None:
        self._node = node
        self.use_sim_time = use_sim_time
        self._sim_ns = 0
        self._cond = threading.Condition()
        self._sub: Subscriber | None = None
        if use_sim_time:
            clock_class = _msg.get_message_class("rosgraph_msgs/Clock")
            self._sub = Subscriber("/clock", clock_class, self._on_clock, queue_size=1, node=node)
            node.on_shutdown(self._wake)

    def _on_clock(self, m: Any) -> None:
        with self._cond:
            self._sim_ns = m.clock.to_nsec()
            self._cond.notify_all()

    def _wake(self) -> None:
        with self._cond:
            self._cond.notify_all()

    def now_nsec(self) -> int:
        return self._sim_ns if self.use_sim_time else time.time_ns()

    def now(self) -> Time:
        return Time.from_nsec(self.now_nsec())

    def sleep(self, duration: Any) -> None:
        """Sleep ``duration`` (seconds or ``Duration``) of this node's ROS time."""
        secs = _to_sec(duration)
        if not self.use_sim_time:
            if secs <= 0:
                if self._node.is_shutdown():
                    raise ROSInterruptException("ROS shutdown request")
                return
            if self._node.wait_shutdown(secs):
                raise ROSInterruptException("ROS shutdown request")
            return
        self.sleep_until_nsec(self._sim_ns + int(secs * 1e9))

    def sleep_until_nsec(self, target: int) -> None:
        if not self.use_sim_time:
            self.sleep((target - time.time_ns()) / 1e9)
            return
        with self._cond:
            start = self._sim_ns
            while self._sim_ns < target:
                if self._node.is_shutdown():
                    raise ROSInterruptException("ROS shutdown request")
                self._cond.wait(0.1)
                if self._sim_ns < start:
                    raise ROSTimeMovedBackwardsException(self._sim_ns / 1e9)
        if self._node.is_shutdown():
            raise ROSInterruptException("ROS shutdown request")


def _clock() -> Clock | None:
    node = default_node()
    return node.clock if node is not None else None


def get_rostime() -> Time:
    """Current ROS time of the default node (wall time before ``init_node``)."""
    c = _clock()
    return Time.from_nsec(c.now_nsec() if c else time.time_ns())


def get_time() -> float:
    """Current ROS time in float seconds."""
    c = _clock()
    return (c.now_nsec() if c else time.time_ns()) / 1e9


def sleep(duration: Any) -> None:
    """``rospy.sleep``: sleep in ROS time; ``ROSInterruptException`` on shutdown."""
    c = _clock()
    if c is None:
        secs = _to_sec(duration)
        if secs > 0:
            time.sleep(secs)
        return
    c.sleep(duration)


class Rate:
    """``rospy.Rate(hz, reset=False)``: sleep to keep a loop at ``hz`` in ROS time."""

    def __init__(self, hz: float, reset: bool = False, *, clock: Clock | None = None) -> None:
        if hz <= 0:
            raise ValueError(f"Rate: hz must be positive, not {hz}")
        self._clock = clock
        self.sleep_dur = int(1e9 / hz)
        self._reset = reset
        self.last_time = self._now()

    def _now(self) -> int:
        c = self._clock or _clock()
        return c.now_nsec() if c else time.time_ns()

    def remaining(self) -> Duration:
        return Duration.from_nsec(self._remaining(self._now()))

    def _remaining(self, curr: int) -> int:
        if self.last_time > curr:
            self.last_time = curr
        return self.sleep_dur - (curr - self.last_time)

    def sleep(self) -> None:
        curr = self._now()
        c = self._clock or _clock()
        try:
            if c is None:
                left = self._remaining(curr) / 1e9
                if left > 0:
                    time.sleep(left)
            else:
                c.sleep_until_nsec(curr + self._remaining(curr))
        except ROSTimeMovedBackwardsException:
            if not self._reset:
                raise
            self.last_time = self._now()
            return
        self.last_time += self.sleep_dur
        if curr - self.last_time > self.sleep_dur * 2:
            self.last_time = curr


class TimerEvent:
    """What a ``Timer`` callback receives (rospy's fields)."""

    def __init__(self, last_expected: Time | None, last_real: Time | None, current_expected: Time,
                 current_real: Time, last_duration: float | None) -> None:
        self.last_expected = last_expected
        self.last_real = last_real
        self.current_expected = current_expected
        self.current_real = current_real
        self.last_duration = last_duration


class Timer(threading.Thread, Endpoint):
    """``rospy.Timer(period, callback, oneshot=False, reset=False)``: calls ``callback(TimerEvent)``.

    A follower of its node (an unnamed endpoint, see ``endpoint``): moved by ``Node.adopt``, it
    keeps running on the new node's clock.
    """

    owned = False

    def __init__(self, period: Any, callback: Callable[[TimerEvent], Any], oneshot: bool = False,
                 reset: bool = False, *, node: Node | None = None) -> None:
        super().__init__(name="hrc-timer", daemon=True)
        self._attach(node, None)
        self._announce()
        self._period = _to_sec(period)
        self._callback = callback
        self._oneshot = oneshot
        self._reset = reset
        self.start()

    def shutdown(self) -> None:
        """Stop the timer (it ends at its next wake-up)."""
        self.close()

    def run(self) -> None:
        node = self._node
        clock = node.clock
        rate = Rate(1.0 / self._period, reset=self._reset, clock=clock)
        current_expected = Time.from_nsec(clock.now_nsec() + int(self._period * 1e9))
        last_expected = last_real = last_duration = None
        while not self._closed and not self._node.is_shutdown():
            try:
                rate.sleep()
            except ROSInterruptException:
                if self._node is node or self._node.is_shutdown():
                    return
                node = self._node  # adopted by the init_node node: go on with its clock
                clock = node.clock
                rate = Rate(1.0 / self._period, reset=self._reset, clock=clock)
                continue
            if self._closed or self._node.is_shutdown():
                return
            current_real = Time.from_nsec(clock.now_nsec())
            start = time.time()
            try:
                self._callback(TimerEvent(last_expected, last_real, current_expected, current_real,
                                          last_duration))
            except Exception as exc:  # rospy lets the timer thread die; we log it first
                self._node.log.err(f"Timer callback {self._callback!r} failed: {exc}", stacklevel=0)
                return
            if self._oneshot:
                return
            last_duration = time.time() - start
            last_expected, last_real = current_expected, current_real
            current_expected = Time.from_nsec(current_expected.to_nsec() + int(self._period * 1e9))
