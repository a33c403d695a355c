<?xml version="1.0"?>
<package format="2">
  <name>beginner_tutorials</name>
  <version>0.1.0</version>
  <description>The services of the ROS wiki's beginner tutorials, for the rospy programs of the suite.</description>
  <maintainer email="dev@example.com">hrc_bridge</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
