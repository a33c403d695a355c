"""rospy logging: console output plus ``rosgraph_msgs/Log`` on ``/rosout``.

Like rospy, every node has a *latched* ``/rosout`` publisher (so a late ``/rosout`` subscriber or
recorder gets each node's last line) and ``hrc-bridge core`` aggregates them on ``/rosout_agg``.
Console format is rospy's: ``[INFO] [<ros time>]: message`` (INFO/DEBUG on stdout, WARN and above
on stderr). ``logdebug`` is shown and published only when the node's level is DEBUG.
``*_throttle(period, msg)`` logs at most once per ``period`` seconds of ROS time per call site,
``*_once`` once per call site, ``*_throttle_identical`` when the text changes or the period elapsed.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from typing import TYPE_CHECKING, Any

from hrc_bridge import msg as _msg
from hrc_bridge.transport.clock import get_rostime
from hrc_bridge.transport.registration import default_node
from hrc_bridge.transport.topics import Publisher

if TYPE_CHECKING:  # typing only: node is built on this module
    from hrc_bridge.transport.node import Node

DEBUG, INFO, WARN, ERROR, FATAL = 1, 2, 4, 8, 16
LEVEL_NAMES = {DEBUG: "DEBUG", INFO: "INFO", WARN: "WARN", ERROR: "ERROR", FATAL: "FATAL"}


def _caller(depth: int) -> tuple[str, str, int]:
    try:
        frame = sys._getframe(depth + 1)
    except ValueError:
        return "", "", 0
    return frame.f_code.co_filename, frame.f_code.co_name, frame.f_lineno


def _format(msg: Any, args: tuple) -> str:
    text = str(msg)
    if args:
        try:
            text = text % args
        except (TypeError, ValueError):
            text = " ".join([text, *map(str, args)])
    return text


def emit_console(level: int, text: str, stamp: float) -> None:
    line = f"[{LEVEL_NAMES.get(level, 'INFO')}] [{stamp:.6f}]: {text}\n"
    stream = sys.stdout if level <= INFO else sys.stderr
    try:
        stream.write(line)
        stream.flush()
    except (ValueError, OSError):  # closed stream at interpreter exit
        pass


class Rosout:
    """The logger of one node: console output, and with ``publish`` its latched ``/rosout``
    publisher (an endpoint of ``node``, which stays with it on adoption)."""

    def __init__(self, node: Node, level: int | None = None, publish: bool = True) -> None:
        self._node = node
        self.level = level or INFO
        self._pub: Publisher | None = None
        self._lock = threading.Lock()
        if publish:
            self._log_class = _msg.get_message_class("rosgraph_msgs/Log")
            self._pub = Publisher("/rosout", self._log_class, latch=True, queue_size=100, node=node)

    def log(self, level: int, msg: Any, args: tuple = (), depth: int = 1) -> None:
        """Log ``msg % args``; ``depth`` = frames between the user's call site and this method."""
        if level < self.level:
            return
        text = _format(msg, args)
        now = self._node.clock.now()
        emit_console(level, text, now.to_sec())
        if self._pub is None:
            return
        file, func, line = _caller(depth) if depth > 0 else ("", "", 0)
        record = self._log_class()
        record.header.stamp = now
        record.level = level
        record.name = self._node.name
        record.msg = text
        record.file = os.path.basename(file) if file else ""
        record.function = func
        record.line = line
        record.topics = sorted({e["name"] for e in self._node.endpoints("pub")})
        try:
            with self._lock:
                self._pub.publish(record)
        except Exception:  # logging must never take the node down (e.g. during shutdown)
            pass

    def debug(self, msg: Any, *args: Any, stacklevel: int = 1) -> None:
        self.log(DEBUG, msg, args, stacklevel + 1 if stacklevel else 0)

    def info(self, msg: Any, *args: Any, stacklevel: int = 1) -> None:
        self.log(INFO, msg, args, stacklevel + 1 if stacklevel else 0)

    def warn(self, msg: Any, *args: Any, stacklevel: int = 1) -> None:
        self.log(WARN, msg, args, stacklevel + 1 if stacklevel else 0)

    def err(self, msg: Any, *args: Any, stacklevel: int = 1) -> None:
        self.log(ERROR, msg, args, stacklevel + 1 if stacklevel else 0)

    def fatal(self, msg: Any, *args: Any, stacklevel: int = 1) -> None:
        self.log(FATAL, msg, args, stacklevel + 1 if stacklevel else 0)

    def close(self) -> None:
        if self._pub is not None:
            self._pub.unregister()


# --- module-level functions with rospy's names (used by the facade) ---------------------------------

_once: set[tuple] = set()
_throttle: dict[tuple, int] = {}
_identical: dict[tuple, tuple[int, str]] = {}
_state_lock = threading.Lock()


def _log(level: int, msg: Any, args: tuple, depth: int) -> None:
    node = default_node()
    if node is not None and not node.is_shutdown():
        node.log.log(level, msg, args, depth + 1)
        return
    if level >= INFO:
        emit_console(level, _format(msg, args), time.time())


def _site(depth: int) -> tuple:
    frame = sys._getframe(depth + 1)
    return (frame.f_code.co_filename, frame.f_lineno)


def _now_ns() -> int:
    return get_rostime().to_nsec()


def _make(level: int):
    def plain(msg: Any, *args: Any, **kwargs: Any) -> None:
        _log(level, msg, args, 2)

    def once(msg: Any, *args: Any, **kwargs: Any) -> None:
        site = _site(1)
        with _state_lock:
            if site in _once:
                return
            _once.add(site)
        _log(level, msg, args, 2)

    def throttle(period: float, msg: Any, *args: Any, **kwargs: Any) -> None:
        site = _site(1)
        now = _now_ns()
        with _state_lock:
            last = _throttle.get(site)
            if last is not None and 0 <= now - last < int(float(period) * 1e9):
                return
            _throttle[site] = now
        _log(level, msg, args, 2)

    def throttle_identical(period: float, msg: Any, *args: Any, **kwargs: Any) -> None:
        site = _site(1)
        now = _now_ns()
        text = _format(msg, args)
        with _state_lock:
            prev = _identical.get(site)
            if prev is not None and prev[1] == text and 0 <= now - prev[0] < int(float(period) * 1e9):
                return
            _identical[site] = (now, text)
        _log(level, text, (), 2)

    return plain, once, throttle, throttle_identical


logdebug, logdebug_once, logdebug_throttle, logdebug_throttle_identical = _make(DEBUG)
loginfo, loginfo_once, loginfo_throttle, loginfo_throttle_identical = _make(INFO)
logwarn, logwarn_once, logwarn_throttle, logwarn_throttle_identical = _make(WARN)
logerr, logerr_once, logerr_throttle, logerr_throttle_identical = _make(ERROR)
logfatal, logfatal_once, logfatal_throttle, logfatal_throttle_identical = _make(FATAL)
logout = loginfo
logerror = logerr
