"""Perception of the hand cameras: the pinhole camera model, ArUco markers and HSV colour objects.

Libraries with no transport dependency:

- ``camera``: ``PinholeCamera`` (CameraInfo, conversions, OpenGL matrices), ``render`` (pybullet),
  ``baxter_hand_camera``;
- ``aruco``: ``ArucoDetector`` (DICT_ARUCO_ORIGINAL), ``marker_texture``, ``create_marker_body``;
- ``hsv``: ``HSVDetector`` (the original's colour-object detector), ``DEFAULT_OBJECTS_DB``,
  ``object_rgba``/``create_object_body`` (render colours inside the original's ranges);
- ``messages``: ROS message conversions (Image, CameraInfo, poses, MarkerArray, TF);
- ``tf``: ``TransformBuffer``, the detectors' TF cache;
- ``sim``: ground-truth scenes for the tests and ``bench/vision.py``.

``nodes`` runs the detectors as the original's ROS nodes (``hrc-bridge aruco-detector``,
``hrc-bridge hsv-detector``).
"""
