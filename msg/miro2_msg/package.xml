<?xml version="1.0"?>
<package format="2">
  <name>miro2_msg</name>
  <version>0.1.0</version>
  <description>The subset of MiRo-E's miro2_msg that miro_rl uses, written from the field layouts, wire-identical to the robot's.</description>
  <maintainer email="miro-rl@example.org">miro_rl developers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>std_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
</package>
