<?xml version="1.0"?>
<!-- Minimal manifest so rospkg/rosmsg can find these definitions (reference definitions). -->
<package format="2">
  <name>rosapi</name>
  <version>0.0.0</version>
  <description>rosapi message definitions (reference copy for ROS 1 wire compatibility)</description>
  <maintainer email="none@example.invalid">none</maintainer>
  <license>BSD</license>
</package>
