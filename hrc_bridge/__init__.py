"""hrc_bridge: the supportive human-robot collaboration system, ported to pure Python.

Rooms (each a subpackage, arrows one way):

- ``msg``: ROS 1 message types (bundled definitions + one rosbags type store, genpy-style classes).
- ``transport``: a rospy-compatible client library over Eclipse Zenoh (facade: ``hrc_bridge.rospy``).
- ``bag``: rosbag tooling on ``rosbags.rosbag1``, byte-compatible with real ROS 1.
- ``planner``: HTM, the supportive POMDP, POMCP, baselines, evaluation, the supportive controller.
- ``baxter``: the pybullet Baxter, the original scene, the action provider and the simulated builder.
- ``vision``: ArUco and HSV single-view pose estimation on the hand cameras.
"""

__version__ = "0.1.0"
