"""``rospy.impl.transport``: rospy's connection directions (the transport itself is Zenoh)."""

from __future__ import annotations

from hrc_bridge.rospy.exceptions import TransportException, TransportInitError, TransportTerminated

__all__ = ["BIDIRECTIONAL", "INBOUND", "OUTBOUND", "TransportException", "TransportInitError",
           "TransportTerminated"]

OUTBOUND = "o"
INBOUND = "i"
BIDIRECTIONAL = "b"
