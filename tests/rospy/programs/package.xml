<?xml version="1.0"?>
<package format="2">
  <name>rospy_programs</name>
  <version>0.1.0</version>
  <description>The rospy programs of the suite, as a package: its launch files start them by pkg/type.</description>
  <maintainer email="dev@example.com">hrc_bridge</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
