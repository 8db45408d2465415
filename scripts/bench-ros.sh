#!/usr/bin/env bash
# Figures for the miro_rl nodes on this machine, on a roscore of its own (a spare loopback port):
#  1. memory (VmRSS, VmHWM from /proc/<pid>/status) and CPU (% of one core, utime+stime from
#     /proc/<pid>/stat over a BENCH_WINDOW-second window) of battery_learner, engagement_learner,
#     miro_bridge, hearing and mock_miro (and vision and mock_cameras when they are built), idle
#     and under the mock robot's full load: 50 Hz sensors (cliff and sonar included), mics at 40
#     blocks/s through the hearing node, camera frames when mock_cameras runs;
#     and (when vision and mock_cameras are built) a camera phase: the bridge with mock_cameras at
#     15 fps x 2, the vision node looking at every frame (~max_rate 15), alice in view (her photos,
#     recognised from a gallery enrolled here) and the ball tracked (track_ball), so that faces and
#     ball percepts reach the bridge at the full rate while the mics flow into the hearing node;
#     the faces/ball messages that reached the topics in the window are counted;
#  2. head-pat-to-action latency over BENCH_PATS pats (crates/miro_rl_nodes/examples/bench_ros.rs
#     says exactly what is timed).
# Uses the release binaries in target/ros (runs scripts/build.sh when they are missing) and builds
# the bench client. About 3 minutes. Every process it starts is stopped on exit.
#   bash scripts/bench-ros.sh
#   BENCH_WINDOW=20 BENCH_PATS=1000 BENCH_DEBOUNCE=0.02 bash scripts/bench-ros.sh
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "$MIRO_RL_ROOT"
WINDOW="${BENCH_WINDOW:-20}"     # s per CPU measurement
WARMUP="${BENCH_WARMUP:-5}"      # s after start before measuring
PATS="${BENCH_PATS:-1000}"
DEBOUNCE="${BENCH_DEBOUNCE:-0.02}" # s: miro_bridge ~touch/debounce for the latency run (config: 0.25)
HOLD_MS=20
GAP_MS=40                        # release time between pats: must exceed the debounce
LIB="$MIRO_RL_PREFIX/lib/miro_rl"
[ -x "$LIB/miro_bridge" ] || bash scripts/build.sh
cargo build --release -q -p miro_rl_nodes --example bench_ros
BENCH="${CARGO_TARGET_DIR:-$MIRO_RL_ROOT/target}/release/examples/bench_ros"
HZ="$(getconf CLK_TCK)"
# Each node in-process (no supervisor), so that /proc/<pid> of roslaunch's child is the node itself.
export MIRO_RL_SUPERVISE=0

source "$MIRO_RL_ROOT/scripts/bench-common.sh"
bench_start miro_rl_bench

child_pid() { # $1 parent pid, $2 binary name: the child of $1 running that binary
  local c exe
  for c in $(pgrep -P "$1" || true); do
    exe="$(tr '\0' '\n' < "/proc/$c/cmdline" 2>/dev/null | head -1)"
    [ "$(basename "$exe")" = "$2" ] && { echo "$c"; return 0; }
  done
  return 1
}
wait_children() { # $1 launch pid, then binary names: prints name=pid for each
  local launch=$1 n p i out
  shift
  for n in "$@"; do
    for i in $(seq 150); do
      p="$(child_pid "$launch" "$n")" && break
      kill -0 "$launch" 2>/dev/null || { echo "bench: roslaunch exited" >&2; return 1; }
      [ "$i" = 150 ] && { echo "bench: $n did not start" >&2; return 1; }
      sleep 0.2
    done
    out+="$n=$p "
  done
  echo "$out"
}
ticks() { awk '{ sub(/^.*\) /, ""); print $12 + $13 }' "/proc/$1/stat"; } # utime + stime
kb() { awk -v k="$2:" '$1 == k { print $2 }' "/proc/$1/status"; }
measure() { # $1 phase label, then name=pid pairs: one result line per node
  local phase=$1 np t0=() start end i=0 name pid
  shift
  start="$(date +%s.%N)"
  for np in "$@"; do t0[i++]="$(ticks "${np#*=}")"; done
  sleep "$WINDOW"
  end="$(date +%s.%N)"
  i=0
  for np in "$@"; do
    name="${np%%=*}" pid="${np#*=}"
    kill -0 "$pid" 2>/dev/null || { echo "bench: $name died during the $phase phase" >&2; exit 1; }
    awk -v ph="$phase" -v n="$name" -v a="${t0[i++]}" -v b="$(ticks "$pid")" -v s="$start" -v e="$end" \
      -v hz="$HZ" -v rss="$(kb "$pid" VmRSS)" -v hwm="$(kb "$pid" VmHWM)" \
      'BEGIN { printf "%-19s %-5s %9.2f %9.2f %8.2f\n", n, ph, rss * 1024 / 1e6, hwm * 1024 / 1e6, (b - a) / hz / (e - s) * 100 }' \
      >> "$WORK/results"
  done
}

NODES=(battery_learner engagement_learner miro_bridge hearing mock_miro)
LOAD_NODES=("${NODES[@]}")
VISION=false
if [ -x "$LIB/vision" ] && [ -x "$LIB/mock_cameras" ]; then
  VISION=true
  NODES+=(vision)
  LOAD_NODES+=(vision mock_cameras)
fi
LOAD0="$(cut -d' ' -f1-3 /proc/loadavg)" # other work on the machine skews the figures: say so

# suite_include NAME=VALUE...: suite.launch for robot `miro`, with these args, for a launch file.
suite_include() {
  local kv
  echo '    <include file="$(find miro_rl)/launch/suite.launch">'
  echo '      <arg name="robot" value="miro"/>'
  for kv in "$@"; do echo "      <arg name=\"${kv%%=*}\" value=\"${kv#*=}\"/>"; done
  echo '    </include>'
}

# Phase 1, idle: the suite for robot `miro` with no mock (no sensor input, no persons), and a
# mock_miro of its own (robot `idle_mock`, no users) that nobody subscribes to.
cat > "$WORK/idle.launch" <<EOF
<launch>
  <group ns="miro">
$(suite_include run_vision="$VISION" data_dir="$WORK/data_idle")
  </group>
  <group ns="idle_mock">
    <node pkg="miro_rl" type="mock_miro" name="mock_miro"><param name="robot" value="idle_mock"/></node>
  </group>
</launch>
EOF
# measure_phase NAME ROSLAUNCH-ARGS...: launch, wait for the nodes, warm up, measure, stop.
measure_phase() {
  local name="$1" pairs nodes
  shift
  case "$name" in
    load) nodes=("${LOAD_NODES[@]}") ;;
    camera) nodes=("${CAMERA_NODES[@]}") ;;
    *) nodes=("${NODES[@]}") ;;
  esac
  roslaunch "$@" > "$WORK/${name}_launch.log" 2>&1 &
  PIDS+=($!)
  pairs="$(wait_children "${PIDS[0]}" "${nodes[@]}")"
  if [ "$name" = camera ]; then camera_setup; fi
  sleep "$WARMUP"
  local counter=""
  if [ "$name" = camera ]; then
    /usr/bin/python3 "$WORK/count.py" "$WINDOW" > "$WORK/camera_counts" 2>&1 &
    counter=$!
  fi
  # shellcheck disable=SC2086
  measure "$name" $pairs
  if [ -n "$counter" ]; then wait "$counter" || true; fi
  stop_phase
}
echo "bench: idle phase (${WARMUP} s warm-up, ${WINDOW} s window)..." >&2
measure_phase idle "$WORK/idle.launch"

# Phase 2, load: roslaunch miro_rl mock.launch (mock with its scripted users alice and bob,
# 50 Hz sensors; both learners; bridge at 50 Hz control).
echo "bench: load phase (mock.launch, full 50 Hz sensor load)..." >&2
measure_phase load miro_rl mock.launch robot:=miro vision:="$VISION" data_dir:="$WORK/data_load"

# Phase 2b, camera: the bridge under camera percepts at the full rate (see the top).
CAMERA_NODES=(miro_bridge hearing mock_miro vision mock_cameras)
camera_setup() { # alice in front of the robot, the ball in front of it, track_ball
  rostopic pub -l /miro/mock/present std_msgs/String "data: alice" > /dev/null 2>&1 &
  PIDS+=($!)
  rostopic pub -l /miro/engagement/action miro_rl_msgs/EngagementAction "{seq: 1, action: track_ball}" \
    > /dev/null 2>&1 &
  PIDS+=($!)
  sleep 10 # the vision node loads its models; the robot finds the ball
}
if $VISION; then
  GALLERY="$WORK/gallery.yaml"
  "$MIRO_RL_PREFIX/bin/miro-rl" face enroll --gallery "$GALLERY" --id alice "$MIRO_RL_TEST_IMAGES/obama.jpg" \
    > "$WORK/enroll.log"
  cat > "$WORK/camera.launch" <<EOF
<launch>
  <group ns="miro">
$(suite_include run_learners=false data_dir="$WORK/data_camera" gallery="$GALLERY")
    <param name="vision/max_rate" value="15.0"/>
    <param name="miro_bridge/action_timeout" value="600.0"/>
    <param name="miro_bridge/controller/ball/approach_distance" value="0.4"/>
    <node pkg="miro_rl" type="mock_miro" name="mock_miro">
      <param name="robot" value="miro"/>
      <rosparam file="\$(find miro_rl)/config/mock.yaml" command="load"/>
      <rosparam file="\$(find miro_rl)/config/dock.yaml" command="load"/>
      <rosparam param="world">{ball: {x: 0.9, y: 0.0}}</rosparam>
      <rosparam param="personas">[]</rosparam>
      <param name="publish_person" value="false"/>
    </node>
    <node pkg="miro_rl" type="mock_cameras" name="mock_cameras">
      <rosparam file="\$(find miro_rl)/config/mock_cameras.yaml" command="load"/>
      <rosparam param="personas" subst_value="true">[\$(find miro_rl)/config/persona_alice.yaml]</rosparam>
      <param name="face_dir" value="$MIRO_RL_TEST_IMAGES"/>
    </node>
  </group>
</launch>
EOF
  cat > "$WORK/count.py" <<'EOF'
import sys
import time

import rospy
from miro_rl_msgs.msg import Ball, Faces
from std_msgs.msg import Int16MultiArray

n = {"faces": 0, "with_face": 0, "ball": 0, "ball_seen": 0, "mics": 0}


def on_faces(m):
    n["faces"] += 1
    n["with_face"] += bool(m.faces)


def on_ball(m):
    n["ball"] += 1
    n["ball_seen"] += m.seen


def on_mics(m):
    n["mics"] += 1


rospy.init_node("bench_count", anonymous=True)
rospy.Subscriber("/miro/faces", Faces, on_faces)
rospy.Subscriber("/miro/ball", Ball, on_ball)
rospy.Subscriber("/miro/sensors/mics", Int16MultiArray, on_mics)
w = float(sys.argv[1])
time.sleep(w)
print("camera: per second over %.0f s: faces %.1f (%.1f with a face), ball %.1f (%.1f seen), mics blocks %.1f"
      % (w, n["faces"] / w, n["with_face"] / w, n["ball"] / w, n["ball_seen"] / w, n["mics"] / w))
EOF
  echo "bench: camera phase (mock_cameras 15 fps x 2, vision at 15 Hz per camera, alice and the ball in view)..." >&2
  measure_phase camera "$WORK/camera.launch"
fi

# Phase 3, latency: bridge + engagement_learner (config/bridge.yaml and config/engagement.yaml,
# with ~touch/debounce lowered so that pats can come every HOLD+GAP ms), no mock; the bench client
# keeps alice in view and pats.
echo "bench: latency phase ($PATS pats, debounce ${DEBOUNCE} s)..." >&2
rosparam load config/bridge.yaml /lat/miro_bridge
rosparam load config/dock.yaml /lat/miro_bridge
rosparam set /lat/miro_bridge/touch/debounce "$DEBOUNCE"
rosparam load config/engagement.yaml /lat/engagement_learner
"$LIB/miro_bridge" __name:=miro_bridge __ns:=/lat _robot:=lat > "$WORK/lat_bridge.log" 2>&1 &
PIDS+=($!)
"$LIB/engagement_learner" __name:=engagement_learner __ns:=/lat _data_dir:="$WORK/data_lat" \
  > "$WORK/lat_learner.log" 2>&1 &
PIDS+=($!)
"$BENCH" --ns /lat --pats "$PATS" --hold-ms "$HOLD_MS" --gap-ms "$GAP_MS" > "$WORK/latency" 2> "$WORK/bench_client.log" || {
  cat "$WORK/bench_client.log" >&2
  exit 1
}
stop_phase

# The table.
echo
echo "miro_rl ROS bench: $(nproc) cores, loopback, release binaries ($LIB), $(date -u +%Y-%m-%dT%H:%MZ)"
echo "CPU: utime+stime over ${WINDOW} s after ${WARMUP} s warm-up; MB = 10^6 bytes; load average at the start: $LOAD0"
echo "idle: suite with no input, mock_miro alone (no users, no subscribers); load: roslaunch miro_rl mock.launch"
echo "load: mock sensors at 50 Hz (incl. cliff, sonar), mics 40 blocks/s into hearing, camera frames: $VISION"
echo "      (miro_bridge before the closed-loop controller: 3.45 % of one core under the 50 Hz load, no mics; 3.79 % with mics)"
echo "camera: the bridge, hearing, mock_miro, vision (~max_rate 15) and mock_cameras (15 fps x 2); alice and the ball in view, track_ball"
echo "each node measured in-process (MIRO_RL_SUPERVISE=0: no supervisor process in front of it)"
printf '%-19s %-5s %9s %9s %8s\n' node phase "RSS MB" "HWM MB" "CPU %"
sort -s -k1,1 "$WORK/results"
echo
if [ -f "$WORK/camera_counts" ]; then cat "$WORK/camera_counts"; fi
sed 's/^/latency: /' "$WORK/latency"
echo "latency: action = pat published on /lat/sensors/touch_head -> next /lat/engagement/action received"
echo "latency: bridge = same pat -> first /lat/motion_state with that action's seq (sent by the bridge"
echo "latency:          right after the action's first control/cmd_vel frame)"
echo "latency: miro_bridge ~touch/debounce = ${DEBOUNCE} s for this run (config/bridge.yaml: 0.25 s); pat held ${HOLD_MS} ms, released ${GAP_MS} ms"
echo
max_hwm="$(sort -k4,4 -g "$WORK/results" | tail -1)"
bridge_cpu="$(awk '$1 == "miro_bridge" && $2 == "load" { print $5 }' "$WORK/results")"
p99="$(awk '/^pat->engagement\/action/ { for (i = 1; i <= NF; i++) if ($i ~ /^p99=/) { sub("p99=", "", $i); print $i } }' "$WORK/latency")"
verdict() { awk -v v="$1" -v t="$2" 'BEGIN { print (v + 0 < t + 0) ? "PASS" : "FAIL" }'; }
# shellcheck disable=SC2086
set -- $max_hwm
echo "target: RSS < 10 MB per node:                 worst VmHWM $4 MB ($1, $2) -> $(verdict "$4" 10)"
echo "target: miro_bridge < 5 % of one core (load): $bridge_cpu % -> $(verdict "$bridge_cpu" 5)"
camera_cpu="$(awk '$1 == "miro_bridge" && $2 == "camera" { print $5 }' "$WORK/results")"
if [ -n "$camera_cpu" ]; then
  echo "target: miro_bridge < 5 % of one core (camera): $camera_cpu % -> $(verdict "$camera_cpu" 5)"
  echo "pi3b+: miro_bridge (camera) about $(awk -v c="$camera_cpu" 'BEGIN { printf "%.0f-%.0f", 10 * c, 20 * c }') % of one Cortex-A53 core (10-20x this box)"
fi
# The engagement learner takes its inputs in stamp order once ROS time has passed them by
# ~reorder_window (default 0.1 s, for exact replay): the pat's reward waits that long.
window_ms="$(awk -v w="${BENCH_REORDER_WINDOW:-0.1}" 'BEGIN { print 1000 * w }')"
echo "target: p99 pat->action < reorder window + 5 ms (loopback): $p99 ms -> $(verdict "$p99" "$((window_ms + 5))")"
