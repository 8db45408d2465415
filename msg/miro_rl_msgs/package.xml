<?xml version="1.0"?>
<package format="2">
  <name>miro_rl_msgs</name>
  <version>0.1.0</version>
  <description>Messages and services of the miro_rl node suite.</description>
  <maintainer email="miro-rl@example.org">miro_rl developers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>std_msgs</depend>
</package>
