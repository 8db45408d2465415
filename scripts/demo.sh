#!/usr/bin/env bash
# The main job: installs what is missing, builds, starts a roscore, runs the whole suite
# against the mock robot (battery 600x faster than real time, two scripted users), and shows
# what it learns, live. Ctrl-C stops everything cleanly (tables are saved on the way out).
#
#   scripts/demo.sh [seconds [roslaunch args...]]     (seconds 0 or none: run until Ctrl-C)
#   e.g. scripts/demo.sh 0 engagement_config:=$PWD/tests/engagement_fast.yaml   (learns faster)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
bash "$here/install-deps.sh"
bash "$here/build.sh"
source "$here/env.sh"
duration="${1:-0}"
robot="${MIRO_ROBOT_NAME:-miro}"
export ROS_HOME="${ROS_HOME:-$MIRO_RL_ROOT/target/demo_ros_home}"
mkdir -p "$ROS_HOME"
port="${MIRO_RL_PORT:-11311}"
export ROS_MASTER_URI="http://localhost:$port"
pids=()
cleanup() {
  trap - INT TERM EXIT
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  echo "demo: stopped; tables are in $ROS_HOME/miro_rl/$robot (inspect them: target/ros/bin/miro-rl inspect FILE)"
}
trap cleanup INT TERM EXIT
if ! rosnode list >/dev/null 2>&1; then
  roscore -p "$port" >"$ROS_HOME/roscore.out" 2>&1 &
  pids+=($!)
  for _ in $(seq 50); do rosnode list >/dev/null 2>&1 && break; sleep 0.2; done
  if ! rosnode list >/dev/null 2>&1; then
    echo "demo: the roscore on port $port did not answer within 10 s; its output:" >&2
    cat "$ROS_HOME/roscore.out" >&2
    exit 1
  fi
fi
# The mock's cameras show alice and bob (real photos); the vision node knows them from this gallery,
# enrolled from other photos as a researcher would (miro-rl face enroll). Kept across runs.
gallery="$ROS_HOME/miro_rl/$robot/gallery.yaml"
if [ ! -f "$gallery" ]; then
  mkdir -p "$(dirname "$gallery")"
  "$MIRO_RL_PREFIX/bin/miro-rl" face enroll --gallery "$gallery" --id alice "$MIRO_RL_TEST_IMAGES/obama.jpg"
  "$MIRO_RL_PREFIX/bin/miro-rl" face enroll --gallery "$gallery" --id bob "$MIRO_RL_TEST_IMAGES/biden.jpg"
fi
echo "demo: roslaunch output goes to $ROS_HOME/roslaunch.out"
roslaunch miro_rl mock.launch robot:="$robot" battery_time_scale:=600 output:=log "${@:2}" >"$ROS_HOME/roslaunch.out" 2>&1 &
pids=($! "${pids[@]}")
"$MIRO_RL_ROOT/scripts/monitor.py" "$robot" &
pids=($! "${pids[@]}")
if [ "$duration" -gt 0 ]; then sleep "$duration"; else wait "${pids[0]}"; fi
