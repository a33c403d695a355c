"""``rospy.service``: ``ServiceException`` and the service classes (``rospy.Service``...)."""

from __future__ import annotations

from hrc_bridge.transport.exceptions import ServiceException
from hrc_bridge.transport.services import Service, ServiceProxy, wait_for_service

__all__ = ["Service", "ServiceException", "ServiceProxy", "wait_for_service"]
