"""``rosgraph`` on hrc_bridge: ``rosgraph.names``, ``rosgraph.Master`` and the network helpers tools use.

``Master`` answers from the Zenoh graph (see :mod:`hrc_bridge.rosgraph.masterapi`); under
``hrc-bridge exec`` ``import rosgraph`` is this package.
"""

from __future__ import annotations

import os
import sys

from hrc_bridge.rosgraph import names
from hrc_bridge.rosgraph.masterapi import (
    Master,
    MasterError,
    MasterException,
    MasterFailure,
    ROSMasterException,
    is_online,
)
from hrc_bridge.transport.names import myargv as _myargv

__all__ = [
    "ROS_HOSTNAME",
    "ROS_IP",
    "ROS_IPV6",
    "ROS_MASTER_URI",
    "ROS_NAMESPACE",
    "Master",
    "MasterError",
    "MasterException",
    "MasterFailure",
    "ROSMasterException",
    "get_master_uri",
    "is_master_online",
    "myargv",
    "names",
]

ROS_MASTER_URI = "ROS_MASTER_URI"
ROS_IP = "ROS_IP"
ROS_IPV6 = "ROS_IPV6"
ROS_HOSTNAME = "ROS_HOSTNAME"
ROS_NAMESPACE = "ROS_NAMESPACE"


def myargv(argv: list[str] | None = None) -> list[str]:
    """``argv`` (default ``sys.argv``) without remapping arguments."""
    return _myargv(sys.argv if argv is None else argv)


def get_master_uri(env: dict[str, str] | None = None, argv: list[str] | None = None) -> str:
    """``__master:=`` on ``argv``, else ``$ROS_MASTER_URI``, else the graph's own URI."""
    for arg in sys.argv if argv is None else argv:
        if arg.startswith("__master:="):
            return arg[len("__master:="):]
    return (os.environ if env is None else env).get(ROS_MASTER_URI) or "zenoh://localhost/"


is_master_online = is_online
