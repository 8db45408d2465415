# Sourced by scripts/bench-ros.sh and scripts/bench-vision.sh (after env.sh): a work folder, a
# roscore of their own on a spare loopback port, and the stopping of everything they started.
#   bench_start NAME      WORK=/tmp/NAME.XXXXXX, ROS_HOME/ROS_LOG_DIR in it, loopback only, a
#                         master on a free port (ROS_MASTER_URI), cleanup on exit
#   PIDS+=($!)            processes of the current phase (stop_phase stops them: SIGINT, so that
#                         roslaunch stops its nodes, up to 20 s, then SIGKILL)
# On exit: the phase's processes, then the master; WORK is removed on success, kept on failure.

PIDS=()
CORE_PID=""
WORK=""

stop_phase() {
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

bench_cleanup() {
  local rc=$? i
  trap - EXIT INT TERM
  stop_phase
  if [ -n "$CORE_PID" ]; then
    kill -INT "$CORE_PID" 2>/dev/null || true
    for i in $(seq 50); do kill -0 "$CORE_PID" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$CORE_PID" 2>/dev/null || true
  fi
  if [ -n "$WORK" ]; then
    if [ "$rc" = 0 ]; then rm -rf "$WORK"; else echo "bench: failed (rc $rc); logs kept in $WORK" >&2; fi
  fi
  exit "$rc"
}

bench_start() { # $1: name of the work folder
  local i
  WORK="$(mktemp -d "/tmp/$1.XXXXXX")"
  export ROS_HOME="$WORK/ros_home" ROS_LOG_DIR="$WORK/log" ROS_HOSTNAME=localhost
  unset ROS_IP ROS_NAMESPACE
  PORT="$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
  export ROS_MASTER_URI="http://localhost:$PORT"
  trap bench_cleanup EXIT
  trap 'exit 130' INT TERM
  roscore -p "$PORT" > "$WORK/roscore.log" 2>&1 &
  CORE_PID=$!
  for i in $(seq 150); do
    /usr/bin/python3 -c 'import sys, xmlrpc.client; xmlrpc.client.ServerProxy(sys.argv[1]).getUri("bench")' \
      "$ROS_MASTER_URI" 2>/dev/null && return 0
    kill -0 "$CORE_PID" 2>/dev/null || { cat "$WORK/roscore.log" >&2; exit 1; }
    sleep 0.2
  done
  echo "bench: the master on port $PORT did not answer" >&2
  exit 1
}
