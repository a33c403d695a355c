"""A live bridge between a real ROS 1 graph and hrc_bridge (``hrc-bridge ros1-bridge``).

One process: a ROS 1 node of its own on the ROS side (XML-RPC slave API and TCPROS, no rospy, so
no ROS install is needed), hrc_bridge's transport on the other, raw bytes in between (no
re-serialisation) in the zenoh-bridge-ros1 key format. Modules: ``master`` (the ROS master's
XML-RPC API with timeouts), ``tcpros`` (connection headers, bounded service calls), ``node`` (the
bridge's ROS node: slave API, TCPROS server, raw topics and services), ``topics`` and ``services``
(the four kinds of mirror), ``bridge`` (reconciliation, master restarts), ``cli``.

API: ``Bridge(BridgeConfig(...))`` with ``start()``, ``step()``/``run(stop_event)``, ``close()``;
``hrc_bridge.ros1_bridge.cli.main(argv)`` is the command.
"""

from hrc_bridge.ros1_bridge.bridge import Bridge, BridgeConfig

__all__ = ["Bridge", "BridgeConfig"]
