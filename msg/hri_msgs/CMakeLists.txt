# The ROS4HRI messages miro_rl publishes (a copy of hri_msgs' field lists; see package.xml),
# generated the catkin way for rospy/roscpp clients. The Rust nodes compile the .msg files in.
cmake_minimum_required(VERSION 3.0.2)
project(hri_msgs)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)
add_message_files(DIRECTORY msg)
generate_messages(DEPENDENCIES std_msgs)
catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
