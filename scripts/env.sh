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
# The prefix goes first (once, however often this file is sourced): its miro_rl and miro_rl_msgs.
miro_rl_path_first() { # VAR DIR
  case ":${!1:-}:" in *":$2:"*) ;; *) export "$1=$2${!1:+:${!1}}" ;; esac
}
miro_rl_path_last() { # VAR DIR
  case ":${!1:-}:" in *":$2:"*) ;; *) export "$1=${!1:+${!1}:}$2" ;; esac
}
miro_rl_path_first CMAKE_PREFIX_PATH "$MIRO_RL_PREFIX"
miro_rl_path_first ROS_PACKAGE_PATH "$MIRO_RL_PREFIX/share"
miro_rl_path_first PYTHONPATH "$MIRO_RL_PREFIX/lib/python3/dist-packages"
# miro2_msg: ours (in $MIRO_RL_PREFIX/fallback) holds only the 2 of MiRo-E's messages the suite
# uses. Where another miro2_msg is visible (the MiRo MDK's, e.g. ~/mdk/catkin_ws/install sourced
# before this file), ours stays off the paths, so rosmsg, rostopic and the MDK's Python clients see
# the MDK's full package; otherwise ours goes last. The nodes compile the types in and need neither.
# MIRO_RL_MIRO2_MSG says which one this shell uses.
miro_rl_find_miro2_msg() { # prints where another miro2_msg is, or fails
  local d f IFS=:
  for d in ${ROS_PACKAGE_PATH:-}; do
    case "$d" in "" | "$MIRO_RL_PREFIX" | "$MIRO_RL_PREFIX"/*) continue ;; esac
    for f in "$d/package.xml" "$d/miro2_msg/package.xml" "$d"/*/miro2_msg/package.xml; do
      [ -f "$f" ] && [ "$(basename "$(dirname "$f")")" = miro2_msg ] && { dirname "$f"; return 0; }
    done
  done
  for d in ${CMAKE_PREFIX_PATH:-}; do
    case "$d" in "" | "$MIRO_RL_PREFIX" | "$MIRO_RL_PREFIX"/*) continue ;; esac
    [ -f "$d/share/miro2_msg/package.xml" ] && { echo "$d/share/miro2_msg"; return 0; }
  done
  for d in ${PYTHONPATH:-}; do
    case "$d" in "" | "$MIRO_RL_PREFIX" | "$MIRO_RL_PREFIX"/*) continue ;; esac
    [ -f "$d/miro2_msg/__init__.py" ] && { echo "$d/miro2_msg"; return 0; }
  done
  return 1
}
if MIRO_RL_MIRO2_MSG="$(miro_rl_find_miro2_msg)"; then
  export MIRO_RL_MIRO2_MSG
else
  export MIRO_RL_MIRO2_MSG="$MIRO_RL_PREFIX/fallback/share/miro2_msg"
  miro_rl_path_last ROS_PACKAGE_PATH "$MIRO_RL_PREFIX/fallback/share"
  miro_rl_path_last PYTHONPATH "$MIRO_RL_PREFIX/fallback/lib/python3/dist-packages"
fi
unset -f miro_rl_path_first miro_rl_path_last miro_rl_find_miro2_msg
if [ -z "${ROS_IP:-}" ] && [ -z "${ROS_HOSTNAME:-}" ]; then export ROS_HOSTNAME=localhost; fi
# The face photos scripts/fetch-models.sh leaves in its cache: the mock's cameras show them.
export MIRO_RL_TEST_IMAGES="${MIRO_RL_TEST_IMAGES:-${MIRO_RL_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/miro_rl}/test_images}"
export ROS_MASTER_URI="${ROS_MASTER_URI:-http://localhost:11311}"
