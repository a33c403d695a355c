"""``rospy.impl.tcpros_base``: TCPROS constants rospy code imports (the wire here is Zenoh, with
TCPROS-compatible message bytes; see :mod:`hrc_bridge.transport.topics`)."""

from __future__ import annotations

from hrc_bridge.rospy.exceptions import TransportInitError, TransportTerminated

__all__ = ["DEFAULT_BUFF_SIZE", "TCPROS", "TransportInitError", "TransportTerminated"]

TCPROS = "TCPROS"
DEFAULT_BUFF_SIZE = 65536
