"""``rospy.rosconsole``: the logger levels of rospy's console module.

rospy's module also holds the ``rosconsole echo`` tool (``main``), which is not offered here.
"""

from __future__ import annotations

from hrc_bridge.transport.rosout import DEBUG, ERROR, FATAL, INFO, WARN

__all__ = ["DEBUG", "ERROR", "FATAL", "INFO", "NAME", "WARN"]

NAME = "rosconsole"
