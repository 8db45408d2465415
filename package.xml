<?xml version="1.0"?>
<package format="2">
  <name>miro_rl</name>
  <version>0.1.0</version>
  <description>
    Two-level Q-learning for MiRo-E: a battery learner that learns when to go and charge, and a
    face-keyed softmax engagement learner, with a MiRo-E bridge and a mock robot. Rust (rosrust).
  </description>
  <maintainer email="miro-rl@example.org">miro_rl developers</maintainer>
  <!-- Dual-licensed, at your option: MIT or Apache-2.0 (LICENSE-MIT, LICENSE-APACHE), as Cargo.toml's
       "MIT OR Apache-2.0". The face models and test photos keep their own licences (README). -->
  <license>MIT</license>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>miro_rl_msgs</exec_depend>
  <exec_depend>miro2_msg</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <test_depend>rostest</test_depend>
</package>
