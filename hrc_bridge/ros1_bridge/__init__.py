"""A live bridge between a real ROS 1 graph and hrc_bridge (``hrc-bridge ros1-bridge``).

One process: the system's real ``rospy`` (imported only here, see ``rosenv``) on the ROS side,
hrc_bridge's transport on the other, raw bytes in between (no re-serialisation) in the
zenoh-bridge-ros1 key format. Modules: ``rosenv`` (finding rospy), ``master`` (polling the ROS
master with timeouts), ``tcpros`` (raw, bounded TCPROS service calls), ``topics`` and
``services`` (the four kinds of mirror), ``bridge`` (reconciliation, master restarts), ``cli``.

API: ``Bridge(BridgeConfig(...))`` with ``start()``, ``step()``/``run(stop_event)``, ``close()``;
``main(argv)`` is the command.
"""

from hrc_bridge.ros1_bridge.bridge import Bridge, BridgeConfig
from hrc_bridge.ros1_bridge.cli import main
from hrc_bridge.ros1_bridge.rosenv import RospyUnavailable, import_rospy

__all__ = ["Bridge", "BridgeConfig", "RospyUnavailable", "import_rospy", "main"]
