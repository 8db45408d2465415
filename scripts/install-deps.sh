#!/usr/bin/env bash
# Installs what miro_rl needs on a fresh machine: ROS 1 (Debian's packages, unless a ROS
# distribution such as Noetic is already under /opt/ros), fonts for PNG plots, and a Rust
# toolchain check. Idempotent: does nothing that is already done. Needs root for apt-get.
set -euo pipefail

ROS_DEBS=(ros-core python3-rostest python3-rospy ros-std-msgs ros-sensor-msgs ros-geometry-msgs ros-nav-msgs
  ros-std-srvs python3-std-msgs python3-sensor-msgs python3-geometry-msgs python3-nav-msgs python3-std-srvs
  python3-rosbag)
EXTRA_DEBS=(fonts-dejavu-core libdlib-dev libopenblas-dev liblapack-dev)
# Building in a catkin workspace (scripts/catkin-check.sh): catkin_make, message generation, the
# standard messages' CMake configs, rosrun (part of a ROS distribution under /opt/ros already).
CATKIN_DEBS=(catkin ros-message-generation libstd-msgs-dev libsensor-msgs-dev libgeometry-msgs-dev libnav-msgs-dev
  libstd-srvs-dev rosbash)
BUILD_DEBS=(cmake make g++)

have_ros() {
  if compgen -G "/opt/ros/*/setup.bash" >/dev/null; then return 0; fi
  command -v roscore >/dev/null && [ -d /usr/share/std_srvs/srv ] && [ -d /usr/share/nav_msgs/msg ] \
    && [ -x /usr/lib/genpy/genmsg_py.py ] && [ -d /usr/share/rostest/nodes ] && command -v rosbag >/dev/null
}

missing=()
if ! have_ros; then missing+=("${ROS_DEBS[@]}"); fi
if ! compgen -G "/opt/ros/*/setup.bash" >/dev/null; then
  for p in "${CATKIN_DEBS[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
fi
for p in "${EXTRA_DEBS[@]}" "${BUILD_DEBS[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  echo "install-deps: apt-get install ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
command -v cargo >/dev/null || { echo "install-deps: cargo not found: install Rust (rustup) first" >&2; exit 1; }
echo "install-deps: ROS 1 and system packages ready"
