<?xml version="1.0"?>
<package format="2">
  <name>hri_msgs</name>
  <version>0.9.0</version>
  <description>
    The ROS4HRI (REP-155) messages miro_rl publishes: IdsList, IdsMatch,
    NormalizedRegionOfInterest2D and EngagementLevel. A copy of the field lists of PAL Robotics'
    hri_msgs 0.9.0 (BSD licence), with the same package name, so that the wire checksums (md5)
    match the upstream package's and ROS4HRI clients (pyhri, libhri, hri_rviz) connect. Only the
    definitions are reproduced; the comments are ours. Where the upstream hri_msgs is installed
    (ROS Noetic), use it instead: the checksums are the same.
  </description>
  <maintainer email="miro-rl@example.org">miro_rl developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
