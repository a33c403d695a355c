<?xml version="1.0"?>
<!-- hrc_bridge's stand-in for the ROS package svox_tts, found by $(find svox_tts) when no real svox_tts is on
     ROS_PACKAGE_PATH or HRC_BRIDGE_PACKAGE_PATH. It holds only the launch files the original system
     includes, mapped to hrc_bridge's nodes. -->
<package format="2">
  <name>svox_tts</name>
  <version>0.1.0</version>
  <description>hrc_bridge stand-in: ScazLab's svox_tts text-to-speech: /svox_tts/speech is served by hrc_bridge's action provider.</description>
  <maintainer email="hrc_bridge@localhost">hrc_bridge</maintainer>
  <license>MIT</license>
</package>
