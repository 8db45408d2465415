# The subset of MiRo-E's miro2_msg that miro_rl uses (wire-identical), generated the catkin way.
#
# On a robot or workstation where Consequential Robotics' MDK is installed, its full miro2_msg is
# the one to use: do not put this package into a workspace there. If another miro2_msg is already
# visible (an underlay on CMAKE_PREFIX_PATH, such as ~/mdk/catkin_ws/install), configuring stops
# here with that advice, because this 2-message copy would hide the MDK's other messages from
# every rospy/rosmsg client of the workspace.
cmake_minimum_required(VERSION 3.0.2)
project(miro2_msg)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs sensor_msgs geometry_msgs nav_msgs)
# Find an MDK miro2_msg before generating ours.
string(REPLACE ":" ";" _prefixes "$ENV{CMAKE_PREFIX_PATH}")
foreach(prefix ${_prefixes})
  if(EXISTS "${prefix}/share/miro2_msg/package.xml"
     AND NOT "${prefix}" STREQUAL "${CATKIN_DEVEL_PREFIX}" AND NOT "${prefix}" STREQUAL "${CMAKE_INSTALL_PREFIX}"
     AND NOT EXISTS "${prefix}/.miro_rl_prefix")
    message(FATAL_ERROR "miro2_msg is already installed in ${prefix} (the MiRo MDK's, presumably): "
      "remove miro_rl's msg/miro2_msg from this workspace's src/ and build against that one "
      "(miro_rl needs only its BatteryState and sensors_package, which the MDK's has).")
  endif()
endforeach()

add_message_files(DIRECTORY msg)
generate_messages(DEPENDENCIES std_msgs sensor_msgs geometry_msgs nav_msgs)
catkin_package(CATKIN_DEPENDS message_runtime std_msgs sensor_msgs geometry_msgs nav_msgs)
