#!/usr/bin/env bash
# Figures for the miro_rl nodes on this machine, on a roscore of its own (a spare loopback port):
#  1. memory (VmRSS, VmHWM from /proc/<pid>/status) and CPU (% of one core, utime+stime from
#     /proc/<pid>/stat over a BENCH_WINDOW-second window) of battery_learner, engagement_learner,
#     miro_bridge, hearing and mock_miro (and vision and mock_cameras when they are built), idle
#     and under the mock robot's full load: 50 Hz sensors (cliff and sonar included), mics at 40
#     blocks/s through the hearing node, camera frames when mock_cameras runs;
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
cargo build --release --locked -q -p miro_rl_nodes --example bench_ros
BENCH="${CARGO_TARGET_DIR:-$MIRO_RL_ROOT/target}/release/examples/bench_ros"
HZ="$(getconf CLK_TCK)"

WORK="$(mktemp -d /tmp/miro_rl_bench.XXXXXX)"
export ROS_HOME="$WORK/ros_home" ROS_LOG_DIR="$WORK/log" ROS_HOSTNAME=localhost
unset ROS_IP ROS_NAMESPACE
PORT="$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://localhost:$PORT"

PIDS=()       # what the current phase started
CORE_PID=""
stop_phase() { # SIGINT (roslaunch then stops its nodes), wait up to 20 s, SIGKILL the rest
  local p alive i
  [ "${#PIDS[@]}" -gt 0 ] || return 0
  for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for i in $(seq 100); do
    alive=0
    for p in "${PIDS[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break
    sleep 0.2
  done
  for p in "${PIDS[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  PIDS=()
}
cleanup() {
  local rc=$? i
  trap - EXIT INT TERM
  stop_phase
  if [ -n "$CORE_PID" ]; then
    kill -INT "$CORE_PID" 2>/dev/null || true
    for i in $(seq 50); do kill -0 "$CORE_PID" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$CORE_PID" 2>/dev/null || true
  fi
  if [ "$rc" = 0 ]; then rm -rf "$WORK"; else echo "bench: failed (rc $rc); logs kept in $WORK" >&2; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

roscore -p "$PORT" > "$WORK/roscore.log" 2>&1 &
CORE_PID=$!
for i in $(seq 150); do
  /usr/bin/python3 -c 'import sys, xmlrpc.client; xmlrpc.client.ServerProxy(sys.argv[1]).getUri("bench")' \
    "$ROS_MASTER_URI" 2>/dev/null && break
  kill -0 "$CORE_PID" 2>/dev/null || { cat "$WORK/roscore.log" >&2; exit 1; }
  [ "$i" = 150 ] && { echo "bench: the master on port $PORT did not answer" >&2; exit 1; }
  sleep 0.2
done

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

# Phase 1, idle: the suite for robot `miro` with no mock (no sensor input, no persons), and a
# mock_miro of its own (robot `idle_mock`, no users) that nobody subscribes to.
cat > "$WORK/idle.launch" <<EOF
<launch>
  <group ns="miro">
    <include file="\$(find miro_rl)/launch/suite.launch">
      <arg name="robot" value="miro"/>
      <arg name="run_vision" value="$VISION"/>
      <arg name="data_dir" value="$WORK/data_idle"/>
    </include>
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
  if [ "$name" = load ]; then nodes=("${LOAD_NODES[@]}"); else nodes=("${NODES[@]}"); fi
  roslaunch "$@" > "$WORK/${name}_launch.log" 2>&1 &
  PIDS+=($!)
  pairs="$(wait_children "${PIDS[0]}" "${nodes[@]}")"
  sleep "$WARMUP"
  # shellcheck disable=SC2086
  measure "$name" $pairs
  stop_phase
}
echo "bench: idle phase (${WARMUP} s warm-up, ${WINDOW} s window)..." >&2
measure_phase idle "$WORK/idle.launch"

# Phase 2, load: roslaunch miro_rl mock.launch (mock with its scripted users alice and bob,
# 50 Hz sensors; both learners; bridge at 50 Hz control).
echo "bench: load phase (mock.launch, full 50 Hz sensor load)..." >&2
measure_phase load miro_rl mock.launch robot:=miro vision:="$VISION" data_dir:="$WORK/data_load"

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
echo "      (miro_bridge before the closed-loop controller: 3.45 % of one core under the 50 Hz load, no mics)"
printf '%-19s %-5s %9s %9s %8s\n' node phase "RSS MB" "HWM MB" "CPU %"
sort -s -k1,1 "$WORK/results"
echo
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
echo "target: p99 pat->action < 5 ms (loopback):    $p99 ms -> $(verdict "$p99" 5)"
