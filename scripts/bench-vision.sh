#!/usr/bin/env bash
# End-to-end figures for the vision node on this machine, on a roscore of its own (a spare loopback
# port): face-to-`person` latency over BENCH_CYCLES cycles of camera frames at 15 fps on both
# cameras (1.5 s without a face, then alice's photo until the node names her), the node's memory
# (VmRSS, VmHWM) with the models loaded, idle and after the run, its CPU (% of one core) while the
# frames flow, frames received vs processed and mean_frame_ms from vision/status.
# crates/miro_rl_nodes/examples/bench_vision.rs says exactly what is timed, and what to expect on
# a Raspberry Pi 3B+.
# Uses the release binaries in target/ros (runs scripts/build.sh when they are missing), a gallery
# made with `miro-rl face enroll` (alice from obama.jpg, bob from biden.jpg), the photos in
# $MIRO_RL_TEST_IMAGES (scripts/fetch-models.sh) and builds the bench client. About 2 minutes.
# Every process it starts is stopped on exit.
#   bash scripts/bench-vision.sh
#   BENCH_CYCLES=40 BENCH_GAP_MS=1500 BENCH_FPS=15 bash scripts/bench-vision.sh
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "$MIRO_RL_ROOT"
CYCLES="${BENCH_CYCLES:-40}"
GAP_MS="${BENCH_GAP_MS:-1500}"   # ms without a face before each face (tracks lost_after: 1 s)
FPS="${BENCH_FPS:-15}"           # frames/s per camera
LIB="$MIRO_RL_PREFIX/lib/miro_rl"
CLI="$MIRO_RL_PREFIX/bin/miro-rl"
[ -x "$LIB/vision" ] && [ -x "$CLI" ] || bash scripts/build.sh
for f in obama.jpg biden.jpg obama2.jpg obama3.jpg; do
  [ -f "$MIRO_RL_TEST_IMAGES/$f" ] || { echo "bench: no $MIRO_RL_TEST_IMAGES/$f (run scripts/fetch-models.sh)" >&2; exit 1; }
done
cargo build --release -q -p miro_rl_nodes --example bench_vision
BENCH="${CARGO_TARGET_DIR:-$MIRO_RL_ROOT/target}/release/examples/bench_vision"
HZ="$(getconf CLK_TCK)"
LOAD0="$(cut -d' ' -f1-3 /proc/loadavg)" # other work on the machine skews the figures: say so

source "$MIRO_RL_ROOT/scripts/bench-common.sh"
bench_start miro_rl_bench_vision

# The gallery: alice and bob from one photo each (the photos shown are others of alice).
GALLERY="$WORK/gallery.yaml"
"$CLI" face enroll --gallery "$GALLERY" --id alice "$MIRO_RL_TEST_IMAGES/obama.jpg" > "$WORK/enroll.log"
"$CLI" face enroll --gallery "$GALLERY" --id bob "$MIRO_RL_TEST_IMAGES/biden.jpg" >> "$WORK/enroll.log"

# The vision node in /vb with config/vision.yaml, in-process (no supervisor: /proc is the node's).
rosparam load config/vision.yaml /vb/vision
rosparam set /vb/vision/config_file "$MIRO_RL_ROOT/config/vision.yaml"
MIRO_RL_SUPERVISE=0 "$LIB/vision" __name:=vision __ns:=/vb _gallery:="$GALLERY" > "$WORK/vision.log" 2>&1 &
VISION_PID=$!
PIDS+=("$VISION_PID")

"$BENCH" --ns /vb --cycles "$CYCLES" --gap-ms "$GAP_MS" --fps "$FPS" --id alice --pid "$VISION_PID" \
  --clk-tck "$HZ" > "$WORK/result" 2> "$WORK/bench_client.log" || {
  cat "$WORK/bench_client.log" "$WORK/vision.log" >&2
  exit 1
}
kill -0 "$VISION_PID" 2>/dev/null || { echo "bench: the vision node died" >&2; cat "$WORK/vision.log" >&2; exit 1; }
cat "$WORK/bench_client.log" >&2 # one line per cycle

echo
echo "miro_rl vision bench: $(nproc) cores shared with other work, loopback, release binaries ($LIB), $(date -u +%Y-%m-%dT%H:%MZ)"
echo "load average at the start: $LOAD0; vision node: config/vision.yaml (max_rate 10 Hz per camera, detect_width 320)"
cat "$WORK/result"
