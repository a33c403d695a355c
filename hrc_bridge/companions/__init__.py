"""Pure-Python counterparts of the small packages around rospy, over hrc_bridge's transport.

Under ``hrc-bridge exec`` (see :mod:`hrc_bridge.msg.compat`) they import under their ROS names:

- :mod:`~hrc_bridge.companions.point_cloud2`: ``sensor_msgs.point_cloud2``;
- :mod:`~hrc_bridge.companions.message_filters`: ``message_filters``;
- :mod:`~hrc_bridge.companions.tf2_ros` and :mod:`~hrc_bridge.companions.tf2_geometry_msgs`;
- :mod:`~hrc_bridge.companions.cv_bridge`: ``cv_bridge`` over numpy and OpenCV.

What each covers and leaves out: docs/rospy.md.
"""
