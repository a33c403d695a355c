"""``rospy.topics``: ``Publisher``, ``Subscriber`` and ``SubscribeListener``."""

from __future__ import annotations

from hrc_bridge import rospy as _rospy
from hrc_bridge.transport.topics import Publisher, Subscriber

__all__ = ["DEFAULT_BUFF_SIZE", "Publisher", "SubscribeListener", "Subscriber"]

DEFAULT_BUFF_SIZE = 65536
SubscribeListener = _rospy.SubscribeListener
