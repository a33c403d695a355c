<?xml version="1.0"?>
<!-- hrc_bridge's stand-in for the ROS package rosbridge_server, found by $(find rosbridge_server) when no real rosbridge_server is on
     ROS_PACKAGE_PATH or HRC_BRIDGE_PACKAGE_PATH. It holds only the launch files the original system
     includes, mapped to hrc_bridge's nodes. -->
<package format="2">
  <name>rosbridge_server</name>
  <version>0.1.0</version>
  <description>hrc_bridge stand-in: rosbridge_suite's websocket server: its node runs 'hrc-bridge rosbridge'.</description>
  <maintainer email="hrc_bridge@localhost">hrc_bridge</maintainer>
  <license>MIT</license>
</package>
