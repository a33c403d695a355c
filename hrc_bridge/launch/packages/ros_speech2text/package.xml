<?xml version="1.0"?>
<!-- hrc_bridge's stand-in for the ROS package ros_speech2text, found by $(find ros_speech2text) when no real ros_speech2text is on
     ROS_PACKAGE_PATH or HRC_BRIDGE_PACKAGE_PATH. It holds only the launch files the original system
     includes, mapped to hrc_bridge's nodes. -->
<package format="2">
  <name>ros_speech2text</name>
  <version>0.1.0</version>
  <description>hrc_bridge stand-in: ScazLab's ros_speech2text: transcripts come from hrc_bridge's simulated builder.</description>
  <maintainer email="hrc_bridge@localhost">hrc_bridge</maintainer>
  <license>MIT</license>
</package>
