#!/usr/bin/env bash
# All the tests, on a fresh machine too: installs what is missing (ROS 1 packages), builds the
# release suite, then runs
#   1. cargo test --workspace: the ROS-free crates (learning core, store, MiRo-E model, CLI) and
#      the nodes crate's tests, which start their own roscore;
#   2. every rostest in tests/*.test, against the mock robot on a real master.
# Prints one `N passed, N failed` line and exits non-zero if anything failed.
#
#   scripts/test.sh [rostest-file-name ...]    (default: all of tests/*.test)
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
bash "$here/install-deps.sh" || exit 1
bash "$here/build.sh" || exit 1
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
run() {
  local name="$1"
  shift
  echo "=== $name"
  local t0=$SECONDS
  if "$@"; then
    passed=$((passed + 1))
    echo "=== $name: passed ($((SECONDS - t0)) s)"
  else
    failed=$((failed + 1))
    failures+=("$name")
    echo "=== $name: FAILED ($((SECONDS - t0)) s)"
  fi
}

if [ $# -eq 0 ]; then
  run "cargo test --workspace" cargo test --workspace --locked
  # The package in a catkin workspace (catkin_make reusing the release build above), rosmsg/rossrv,
  # roslaunch --ros-args, rosparam, and our miro2_msg never hiding the MiRo MDK's.
  run "catkin_make" bash "$here/catkin-check.sh"
  # The soak, short: 3 min of master restarts, kill -9s and bad-input bursts (fixed seed, free port).
  run "soak (short)" bash "$here/soak.sh" --minutes 3 --seed 1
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
