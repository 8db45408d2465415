#!/usr/bin/env bash
# All the tests, on a fresh machine too: installs what is missing (ROS 1 packages), builds the
# release suite, then runs
#   1. cargo test --workspace: the ROS-free crates (learning core, store, MiRo-E model, CLI) and
#      the nodes crate's tests, which start their own roscore;
#   2. every rostest in tests/*.test, against the mock robot on a real master.
# Prints one `N passed, N failed` line and exits non-zero if anything failed.
#
#   scripts/test.sh [rostest-file-name ...]    (default: all of tests/*.test)
#
# MIRO_RL_PREPARED=1 says install-deps.sh and build.sh have just run in this environment (.ci/run
# does so, to build alongside its lint): they are not run again.
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [ "${MIRO_RL_PREPARED:-}" != 1 ]; then
  bash "$here/install-deps.sh" || exit 1
  bash "$here/build.sh" || exit 1
fi
source "$here/env.sh"
cd "$MIRO_RL_ROOT"
export ROS_HOME="${ROS_HOME:-$(mktemp -d)}"
# The vision rostests' gallery: alice and bob enrolled from photos other than the ones the mock shows
# (bob has only one), made the way a researcher enrolls the participants of a trial.
export MIRO_RL_GALLERY="$ROS_HOME/test_gallery.yaml"
rm -f "$MIRO_RL_GALLERY"
"$MIRO_RL_PREFIX/bin/miro-rl" face enroll --gallery "$MIRO_RL_GALLERY" --id alice "$MIRO_RL_TEST_IMAGES/obama.jpg" >/dev/null || exit 1
"$MIRO_RL_PREFIX/bin/miro-rl" face enroll --gallery "$MIRO_RL_GALLERY" --id bob "$MIRO_RL_TEST_IMAGES/biden.jpg" >/dev/null || exit 1

passed=0
failed=0
failures=()
verdict() { # NAME EXIT-CODE START-SECONDS
  if [ "$2" -eq 0 ]; then
    passed=$((passed + 1))
    echo "=== $1: passed ($((SECONDS - $3)) s)"
  else
    failed=$((failed + 1))
    failures+=("$1")
    echo "=== $1: FAILED ($((SECONDS - $3)) s)"
  fi
}
run() { # NAME COMMAND...: runs it, its output as it comes
  local name="$1" t0=$SECONDS rc=0
  shift
  echo "=== $name"
  "$@" || rc=$?
  verdict "$name" "$rc" "$t0"
}
# start NAME COMMAND... runs a step in the background (its output kept aside), alongside what runs
# next; finish NAME waits for it, prints its output and counts it. Only for steps that share nothing
# (folders, ports, cargo's lock on a profile) and measure no timing.
declare -A bg_pid bg_log bg_t0
start() {
  local name="$1"
  shift
  bg_log[$name]="$(mktemp)"
  bg_t0[$name]=$SECONDS
  "$@" >"${bg_log[$name]}" 2>&1 &
  bg_pid[$name]=$!
}
finish() {
  local name="$1" rc=0
  wait "${bg_pid[$name]}" || rc=$?
  echo "=== $name (ran alongside the step before)"
  cat "${bg_log[$name]}"
  rm -f "${bg_log[$name]}"
  verdict "$name" "$rc" "${bg_t0[$name]}"
}

if [ $# -eq 0 ]; then
  # The release binaries were just built: the tidy test's size budgets must find them all.
  run "cargo test --workspace" env MIRO_RL_REQUIRE_BINARIES=1 cargo test --workspace --locked
  # The package in a catkin workspace (catkin_make reusing the release build above), rosmsg/rossrv,
  # roslaunch --ros-args, rosparam, and our miro2_msg never hiding the MiRo MDK's. It times nothing
  # and has a roscore, ROS_HOME and temp folder of its own: it runs alongside the soak.
  start "catkin_make" bash "$here/catkin-check.sh"
  # The soak, short: 3 min of master restarts, kill -9s and bad-input bursts (fixed seed, free port).
  run "soak (short)" bash "$here/soak.sh" --minutes 3 --seed 1
  finish "catkin_make"
  set -- tests/*.test
fi
export MIRO_RL_TEST_REPORT="$ROS_HOME/report.txt"
for t in "$@"; do
  # rostest's own exit code is the verdict (0 all passed, 2 failures, 1 errors); never --text.
  : > "$MIRO_RL_TEST_REPORT"
  run "rostest $(basename "$t")" rostest miro_rl "$(basename "$t")"
  sed 's/^/    /' "$MIRO_RL_TEST_REPORT"
done

echo "$passed passed, $failed failed"
for f in "${failures[@]}"; do echo "  failed: $f"; done
[ "$failed" -eq 0 ]
