#!/usr/bin/env bash
# The soak (issue 8, item 7): the whole suite against the mock robot for a long run at a high battery
# time scale, with master restarts, kill -9s of random nodes and bursts of bad input at random moments
# from a seed; checks every fault is recovered within a bound, no table is lost, corrupted or set back,
# and every node's RSS stays flat; prints a summary table and exits non-zero on any failure.
# Uses the installed prefix (scripts/build.sh; MIRO_RL_PREFIX to pick another). Ctrl-C stops it cleanly.
#
#   scripts/soak.sh [--minutes 30] [--seed 1] [--port P] [--time-scale 300] [--no-vision] ...
#   scripts/soak.sh --help        (every option)
#   scripts/soak.sh --minutes 3   (the short version CI runs)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/env.sh"
for b in battery_learner engagement_learner miro_bridge mock_miro hearing vision mock_cameras; do
  [ -x "$MIRO_RL_PREFIX/lib/miro_rl/$b" ] || { echo "soak: $MIRO_RL_PREFIX/lib/miro_rl/$b missing: run scripts/build.sh" >&2; exit 1; }
done
exec /usr/bin/python3 "$here/soak.py" "$@"
