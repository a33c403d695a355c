"""The root of every error hrc_bridge raises.

Each module keeps its own error class (``BagError``, ``ROSException``, ``LaunchError``, ...), with the
names that rospy, rosbag and roslaunch users already catch; every one of them derives from
:class:`HrcBridgeError`, so ``except HrcBridgeError`` catches anything the package raises on purpose.
This module imports nothing, so any layer may use it.
"""

from __future__ import annotations


class HrcBridgeError(Exception):
    """Base class of the errors hrc_bridge raises: the message is one line naming the problem."""
