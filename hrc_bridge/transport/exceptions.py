"""The rospy exception hierarchy (same names and bases as ``rospy.exceptions``).

Scripts catch these by name (``except rospy.ServiceException``), so the classes and their bases
mirror rospy: ``ROSInterruptException`` is also a ``KeyboardInterrupt`` and
``ROSTimeMovedBackwardsException`` an interrupt. ``InvalidNameError`` is raised for illegal graph
names: rospy raises ``ValueError`` there, we raise a ``ROSException`` that is also a ``ValueError``
so both kinds of handler work. Every class derives from :class:`hrc_bridge.errors.HrcBridgeError`.
"""

from __future__ import annotations

from hrc_bridge.errors import HrcBridgeError


class ROSException(HrcBridgeError):
    """Base exception class for ROS clients."""


class ROSSerializationException(ROSException):
    """A message could not be serialized (e.g. wrong type passed to ``publish``)."""


class ROSInitException(ROSException):
    """The node is not initialized, or cannot be."""


class ROSInterruptException(ROSException, KeyboardInterrupt):
    """A blocking operation was interrupted by shutdown."""


class ROSTimeMovedBackwardsException(ROSInterruptException):
    """ROS time jumped backwards during a sleep (e.g. a bag restarted with ``--clock``)."""

    def __init__(self, time: float | None = None) -> None:
        self.time = time
        super().__init__("ROS time moved backwards")


class ROSInternalException(HrcBridgeError):
    """Unexpected internal failure of the client library."""


class ServiceException(ROSException):
    """A service call failed: no server, the server failed, died or timed out."""


class TransportException(ROSException):
    """The Zenoh session could not be opened or used."""


class TransportTerminated(TransportException):
    """A connection was closed while in use (rospy's name)."""


class TransportInitError(TransportException):
    """A connection could not be set up (rospy's name)."""


class InvalidNameError(ROSException, ValueError):
    """An illegal ROS graph name (topic, service, node, namespace or parameter)."""
