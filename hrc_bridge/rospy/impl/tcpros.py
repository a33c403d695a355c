"""``rospy.impl.tcpros``: TCPROS names rospy code imports (see :mod:`hrc_bridge.rospy.impl.tcpros_base`)."""

from __future__ import annotations

from hrc_bridge.rospy.impl.tcpros_base import DEFAULT_BUFF_SIZE, TCPROS

__all__ = ["DEFAULT_BUFF_SIZE", "TCPROS"]
