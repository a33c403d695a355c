"""rospy-surface tests: real processes on loopback, one isolated graph (own port) per test."""

from hrc_bridge.testing.graph import ros_graph, ros_graph_nocore  # noqa: F401
