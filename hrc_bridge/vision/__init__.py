"""Perception of the hand cameras: the pinhole camera model, ArUco markers and HSV colour objects.

``camera`` (model, pybullet rendering), ``aruco`` (DICT_ARUCO_ORIGINAL markers), ``hsv`` (the
original's colour-object detector and its objects database) are libraries with no transport
dependency; ``nodes`` runs them as the original's ROS nodes.
"""
