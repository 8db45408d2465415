<?xml version="1.0"?>
<package format="2">
  <name>miro_rl_msgs</name>
  <version>0.1.0</version>
  <description>Messages and services of the miro_rl node suite.</description>
  <maintainer email="miro-rl@example.org">miro_rl developers</maintainer>
  <!-- Dual-licensed, at your option: MIT or Apache-2.0 (LICENSE-MIT, LICENSE-APACHE in the repository root). -->
  <license>MIT</license>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
