"""``rospy.exceptions``: rospy's exception classes (the same objects as ``rospy.ROSException``...)."""

from __future__ import annotations

from hrc_bridge.transport.exceptions import (
    ROSException,
    ROSInitException,
    ROSInternalException,
    ROSInterruptException,
    ROSSerializationException,
    ROSTimeMovedBackwardsException,
    TransportException,
)

__all__ = ["ROSException", "ROSInitException", "ROSInternalException", "ROSInterruptException",
           "ROSSerializationException", "ROSTimeMovedBackwardsException", "TransportException",
           "TransportInitError", "TransportTerminated"]


class TransportTerminated(ROSInternalException):
    """A transport was closed while in use (rospy's internal signal; bases as in rospy)."""


class TransportInitError(ROSInternalException):
    """A transport could not be created (bases as in rospy)."""
