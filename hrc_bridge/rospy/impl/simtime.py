"""``rospy.impl.simtime``: simulated time is set up by the node itself (``/use_sim_time`` + ``/clock``,
see :mod:`hrc_bridge.transport.clock`); ``init_simtime()`` reports whether it is in use."""

from __future__ import annotations

from hrc_bridge.rospy import rostime

__all__ = ["init_simtime"]


def init_simtime() -> bool:
    """True (rospy's success value); the node's clock already follows ``/clock`` when sim time is on."""
    rostime.set_rostime_initialized(True)
    return True
