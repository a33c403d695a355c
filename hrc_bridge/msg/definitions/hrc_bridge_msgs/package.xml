<?xml version="1.0"?>
<!-- hrc_bridge's own messages: the supportive planner's decisions, recorded in every session bag. -->
<package format="2">
  <name>hrc_bridge_msgs</name>
  <version>0.1.0</version>
  <description>Messages of hrc_bridge's supportive controller (planner decisions)</description>
  <maintainer email="none@example.invalid">hrc_bridge</maintainer>
  <license>BSD</license>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>std_msgs</depend>
</package>
