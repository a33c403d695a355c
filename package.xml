<?xml version="1.0"?>
<!--
  What this file is for: it makes the hrc_bridge checkout a ROS package that rospack and roslaunch
  find on ROS_PACKAGE_PATH (`$(find hrc_bridge)`, `rosrun hrc_bridge ...`), and lets `rosdep install`
  name its system dependencies. hrc_bridge is not built by catkin: it is a Python distribution,
  installed with `pip install .` (setup.py), which also installs the dependencies that have no rosdep
  key (listed in the comment at the end). Every key below exists in rosdep's default sources
  (rosdistro's rosdep/python.yaml, and ROS Noetic's package names for the test oracle).
-->
<package format="3">
  <name>hrc_bridge</name>
  <version>0.1.0</version>
  <description>
    Pure-Python, ROS 1-compatible port of the supportive human-robot collaboration system
    (rospy-compatible transport over Eclipse Zenoh, rosbag tooling, POMCP supportive planner,
    pybullet Baxter action provider, ArUco/HSV vision). Needs no ROS install at run time.
  </description>
  <maintainer email="hrc-bridge@example.org">hrc_bridge developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>python3-setuptools</buildtool_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <!-- The ROS 1 oracle of the compatibility tests (never a run-time dependency). -->
  <test_depend>rospy</test_depend>
  <test_depend>rosbag</test_depend>
  <test_depend>genmsg</test_depend>
  <test_depend>genpy</test_depend>

  <!-- No rosdep key; installed from PyPI by `pip install .`: eclipse-zenoh, example-robot-data, lz4. -->
</package>
