<?xml version="1.0"?>
<package format="2">
  <name>miro2_msg</name>
  <version>0.1.0</version>
  <description>The subset of MiRo-E's miro2_msg that miro_rl uses, written from the field layouts, wire-identical to the robot's. Where the MiRo MDK is installed, use the MDK's full miro2_msg instead (see CMakeLists.txt).</description>
  <maintainer email="miro-rl@example.org">miro_rl developers</maintainer>
  <!-- Dual-licensed, at your option: MIT or Apache-2.0 (LICENSE-MIT, LICENSE-APACHE in the repository root).
       These .msg files were written from the field layouts; no MDK file is copied. -->
  <license>MIT</license>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
