# The messages and services of the miro_rl node suite, generated the catkin way (genmsg), so that
# rosmsg/rossrv, rostopic and rospy/roscpp clients see them from a catkin workspace's devel or
# install space. The Rust nodes do not need this: rosrust compiles the .msg files in itself.
cmake_minimum_required(VERSION 3.0.2)
project(miro_rl_msgs)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)
add_message_files(DIRECTORY msg)
add_service_files(DIRECTORY srv)
generate_messages(DEPENDENCIES std_msgs)
catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
