"""``rospy.core``: the node's life cycle, logging and rospy's URI helpers."""

from __future__ import annotations

import os
from typing import Any

from hrc_bridge import rospy as _rospy
from hrc_bridge.rospy.impl.validators import ParameterInvalid
from hrc_bridge.transport.rosout import (
    logdebug,
    logdebug_once,
    logdebug_throttle,
    logdebug_throttle_identical,
    logerr,
    logerr_once,
    logerr_throttle,
    logerr_throttle_identical,
    logerror,
    logfatal,
    logfatal_once,
    logfatal_throttle,
    logfatal_throttle_identical,
    loginfo,
    loginfo_once,
    loginfo_throttle,
    loginfo_throttle_identical,
    logout,
    logwarn,
    logwarn_once,
    logwarn_throttle,
    logwarn_throttle_identical,
)

__all__ = ["ROSRPC", "add_client_shutdown_hook", "add_preshutdown_hook", "add_shutdown_hook",
           "get_node_uri", "get_ros_root", "is_initialized", "is_shutdown", "is_shutdown_requested",
           "logdebug", "logdebug_once", "logdebug_throttle", "logdebug_throttle_identical", "logerr",
           "logerr_once", "logerr_throttle", "logerr_throttle_identical", "logerror", "logfatal",
           "logfatal_once", "logfatal_throttle", "logfatal_throttle_identical", "loginfo", "loginfo_once",
           "loginfo_throttle", "loginfo_throttle_identical", "logout", "logwarn", "logwarn_once",
           "logwarn_throttle", "logwarn_throttle_identical", "parse_rosrpc_uri", "signal_shutdown"]

ROSRPC = "rosrpc://"


def parse_rosrpc_uri(uri: str) -> tuple[str, int]:
    """``rosrpc://host:port`` -> ``(host, port)``; anything else raises ``ParameterInvalid`` (rospy's)."""
    if not uri.startswith(ROSRPC):
        raise ParameterInvalid(f"Invalid protocol for ROS service URL: {uri}")
    try:
        dest_addr, dest_port = uri[len(ROSRPC):].split("/")[0].split(":")
        return dest_addr, int(dest_port)
    except ValueError as exc:
        raise ParameterInvalid(f"ROS service URL is invalid: {uri}") from exc


def get_ros_root(required: bool = False, env: dict[str, str] | None = None) -> str | None:
    """``$ROS_ROOT`` (``None`` when unset; ``ROSException`` when ``required``)."""
    root = (os.environ if env is None else env).get("ROS_ROOT")
    if required and not root:
        raise _rospy.ROSException("ROS_ROOT is not set")
    return root


def is_initialized() -> bool:
    """True once ``init_node`` ran (and the node is not shut down)."""
    node = _rospy._node.default_node()
    return node is not None and not node.is_shutdown()


def get_node_uri() -> str:
    return _rospy.get_node_uri()


def is_shutdown() -> bool:
    return _rospy.is_shutdown()


def is_shutdown_requested() -> bool:
    return _rospy.is_shutdown_requested()


def signal_shutdown(reason: str) -> None:
    _rospy.signal_shutdown(reason)


def add_shutdown_hook(h: Any) -> None:
    """``h(reason)`` at shutdown (rospy's internal registration; ``rospy.on_shutdown`` too)."""
    _rospy.on_shutdown(h)


add_client_shutdown_hook = add_shutdown_hook
add_preshutdown_hook = add_shutdown_hook
