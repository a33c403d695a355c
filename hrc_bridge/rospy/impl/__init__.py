"""``rospy.impl``: the rospy internals user code reaches into, each a thin module over hrc_bridge.

rospy's ``impl`` implements XML-RPC and TCPROS; hrc_bridge's transport is Zenoh
(:mod:`hrc_bridge.transport`), so these modules keep rospy's public names (validators,
registration listeners, the sim-time and TCPROS entry points, the transport base classes) and
route them to that transport where they have a meaning here.
"""
