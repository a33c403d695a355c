<?xml version="1.0"?>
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
  <exec_depend>python3-lz4</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- Not in rosdep's default sources: installed from PyPI by setup.py. -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <exec_depend>python3-eclipse-zenoh-pip</exec_depend>
  <exec_depend>python3-example-robot-data-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <!-- The ROS 1 oracle for compatibility tests (Debian packages). -->
  <test_depend>python3-rospy</test_depend>
  <test_depend>python3-rosbag</test_depend>
  <test_depend>python3-genmsg</test_depend>
  <test_depend>python3-genpy</test_depend>

</package>
