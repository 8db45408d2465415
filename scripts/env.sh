# Sourced by the other scripts (and by you: `source scripts/env.sh`) to use the built suite:
# the ROS distribution, the catkin-style install prefix under target/ros, the generated Python
# message classes (for rostopic echo/pub), and loopback-only networking by default.
MIRO_RL_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export MIRO_RL_ROOT
export MIRO_RL_PREFIX="${MIRO_RL_PREFIX:-$MIRO_RL_ROOT/target/ros}"
for setup in /opt/ros/*/setup.bash; do
  # shellcheck disable=SC1090
  [ -f "$setup" ] && [ -z "${ROS_DISTRO:-}" ] && source "$setup"
done
# ROS tools with `#!/usr/bin/env python3` need the system Python (it has rospy), not pyenv's. The
# suite's own scripts select it; a shell that sources this file keeps its own pyenv choice (if
# pyenv is in the way there, run ROS tools as `PYENV_VERSION=system roslaunch ...`).
case "$0" in */scripts/*.sh | scripts/*.sh) export PYENV_VERSION=system ;; esac
case ":$PATH:" in *":/usr/bin:"*) ;; *) PATH="/usr/bin:$PATH" ;; esac
export CMAKE_PREFIX_PATH="$MIRO_RL_PREFIX${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export ROS_PACKAGE_PATH="$MIRO_RL_PREFIX/share${ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}"
export PYTHONPATH="$MIRO_RL_PREFIX/lib/python3/dist-packages${PYTHONPATH:+:$PYTHONPATH}"
if [ -z "${ROS_IP:-}" ] && [ -z "${ROS_HOSTNAME:-}" ]; then export ROS_HOSTNAME=localhost; fi
# The face photos scripts/fetch-models.sh leaves in its cache: the mock's cameras show them.
export MIRO_RL_TEST_IMAGES="${MIRO_RL_TEST_IMAGES:-${MIRO_RL_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/miro_rl}/test_images}"
export ROS_MASTER_URI="${ROS_MASTER_URI:-http://localhost:11311}"
