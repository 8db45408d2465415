#!/usr/bin/env bash
# Checks that miro_rl behaves as a ROS package to ROS users: a throwaway catkin workspace (under a
# temp folder) with the three packages linked into src/, `catkin_make` and `catkin_make install`
# with cargo's target folder reused (the release build scripts/build.sh made: cargo has nothing to
# do), then, from devel/ and install/:
#   rosmsg show / rosmsg md5 of every miro_rl_msgs and miro2_msg message (and the Python class of
#   each, with the same md5), rossrv show of both services, rospack find, the nodes where roslaunch
#   and rosrun look, the face models where the vision node looks, roslaunch --ros-args of
#   suite.launch, mock.launch and robot.launch (every expected arg declared), and a node started
#   with private params from a YAML (roslaunch in devel, rosparam load + rosrun in install) that runs
#   and whose params `rosparam get` reads back;
# and that our miro2_msg never hides the MiRo MDK's: a fake MDK miro2_msg with an extra message
# sourced before scripts/env.sh is still what rosmsg and Python see, our nodes still talk to its
# Python classes, and catkin refuses to build our copy over it.
#
#   scripts/catkin-check.sh          (after scripts/build.sh; CARGO_TARGET_DIR honoured)
#
# A roscore runs on MIRO_RL_CHECK_PORT (default: a free port), loopback only. Exits non-zero on the
# first failure, saying what failed; prints `catkin-check: N passed, 0 failed` otherwise.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=env.sh
source "$here/env.sh"
export PYENV_VERSION=system ROS_HOSTNAME=localhost
unset ROS_IP
root="$MIRO_RL_ROOT"
prefix="$MIRO_RL_PREFIX"
target="${CARGO_TARGET_DIR:-target}"
case "$target" in /*) ;; *) target="$root/$target" ;; esac
[ -x "$target/release/battery_learner" ] || { echo "catkin-check: no release build in $target: run scripts/build.sh first" >&2; exit 1; }
# cargo reuses the build only in the environment it was made in: scripts/build.sh ran it with
# env.sh's ROS_PACKAGE_PATH and CMAKE_PREFIX_PATH (the nodes' build script tracks both).
cargo_env="ROS_PACKAGE_PATH=$ROS_PACKAGE_PATH;CMAKE_PREFIX_PATH=$CMAKE_PREFIX_PATH"
orig_rpp="$ROS_PACKAGE_PATH" orig_cpp="$CMAKE_PREFIX_PATH" orig_pp="${PYTHONPATH:-}"
without_prefix() { # a :-list without the entries at or under $prefix
  local out="" d IFS=:
  for d in $1; do
    case "$d" in "" | "$prefix" | "$prefix"/*) ;; *) out="${out:+$out:}$d" ;; esac
  done
  echo "$out"
}

tmp="$(mktemp -d)"
# The process groups this script started (subshells too), one a line: the only ones it stops.
: >"$tmp/pgids"
export ROS_HOME="$tmp/ros_home" # logs, rospack's cache, the nodes' default data_dir
cleanup() {
  local p
  while read -r p; do kill -INT -- "-$p" 2>/dev/null || true; done <"$tmp/pgids"
  sleep 0.5
  while read -r p; do kill -KILL -- "-$p" 2>/dev/null || true; done <"$tmp/pgids"
  if [ -n "${MIRO_RL_CHECK_KEEP:-}" ]; then echo "catkin-check: kept $tmp" >&2; else rm -rf "$tmp"; fi
}
trap cleanup EXIT
: >"$tmp/ok"
passed() { wc -l <"$tmp/ok"; }
ok() { echo "$*" >>"$tmp/ok"; echo "catkin-check: ok: $*"; }
last_log=""
fail() {
  [ -n "$last_log" ] && [ -f "$last_log" ] && { echo "--- $last_log:" >&2; tail -n 30 "$last_log" >&2; }
  echo "catkin-check: FAILED: $*" >&2
  echo "catkin-check: $(passed) passed, 1 failed"
  exit 1
}
t0=$SECONDS

# The catkin workspace sees nothing of $MIRO_RL_PREFIX: what it finds, it built.
export ROS_PACKAGE_PATH="$(without_prefix "$orig_rpp")" CMAKE_PREFIX_PATH="$(without_prefix "$orig_cpp")"
export PYTHONPATH="$(without_prefix "$orig_pp")"
unset MIRO_RL_PREFIX MIRO_RL_MODELS
ws="$tmp/ws"
mkdir -p "$ws/src"
# The repository's parts but target/: roslaunch walks the package's source folder for launch files,
# and scripts/build.sh's prefix under target/ links back to launch/ (a second copy of each).
mkdir "$ws/src/miro_rl"
for f in "$root"/*; do
  [ "$(basename "$f")" = target ] || ln -s "$f" "$ws/src/miro_rl/"
done
ln -s "$root/msg/miro_rl_msgs" "$ws/src/miro_rl_msgs"
ln -s "$root/msg/miro2_msg" "$ws/src/miro2_msg"
ln -s "$root/msg/hri_msgs" "$ws/src/hri_msgs"
(cd "$ws" && CARGO_TARGET_DIR="$target" catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  "-DMIRO_RL_CARGO_ENV=$cargo_env" install >"$tmp/catkin_make.log" 2>&1) \
  || { tail -n 40 "$tmp/catkin_make.log" >&2; fail "catkin_make install (log above)"; }
grep -Eq '^ *Compiling [A-Za-z0-9_-]+ v[0-9]' "$tmp/catkin_make.log" && echo "catkin-check: note: cargo rebuilt crates (the release build was not reused)"
ok "catkin_make and catkin_make install ($((SECONDS - t0)) s)"

msgs=()
for f in "$root"/msg/miro_rl_msgs/msg/*.msg; do msgs+=("miro_rl_msgs/$(basename "$f" .msg)"); done
for f in "$root"/msg/miro2_msg/msg/*.msg; do msgs+=("miro2_msg/$(basename "$f" .msg)"); done
for f in "$root"/msg/hri_msgs/msg/*.msg; do msgs+=("hri_msgs/$(basename "$f" .msg)"); done
srvs=()
for f in "$root"/msg/miro_rl_msgs/srv/*.srv; do srvs+=("miro_rl_msgs/$(basename "$f" .srv)"); done
nodes=(battery_learner engagement_learner miro_bridge mock_miro hearing vision mock_cameras)
# The args each launch file must declare (README, "On a real MiRo-E").
common_args=(robot energy_config engagement_config bridge_config dock_config data_dir seed learn_online save_period
  run_learners run_bridge output respawn respawn_delay run_hearing hearing_config vision_config gallery models)
declare -A launch_args=(
  [suite.launch]="${common_args[*]} run_vision"
  [robot.launch]="${common_args[*]} run_vision"
  [mock.launch]="${common_args[*]} mock_config personas battery_time_scale vision mock_cameras_config face_dir"
)

free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
start_bg() { # log command...: runs it in its own process group, remembered for cleanup
  local log="$1"
  shift
  last_log="$log"
  setsid "$@" >"$log" 2>&1 &
  echo $! >>"$tmp/pgids"
}
wait_for() { # seconds description command...: retries the command every 0.2 s
  local n=$(($1 * 5)) s="$1" what="$2"
  shift 2
  while ! "$@" >/dev/null 2>&1; do
    n=$((n - 1))
    [ "$n" -gt 0 ] || fail "$what (waited $s s)"
    sleep 0.2
  done
}
port="${MIRO_RL_CHECK_PORT:-$(free_port)}"
export ROS_MASTER_URI="http://localhost:$port"

# What a space ($1: devel or install) must give.
check_space() {
  local space="$1" share pkgdir m md5 py
  set +u # catkin's setup files use unset variables
  # shellcheck disable=SC1090
  source "$ws/$space/setup.bash"
  set -u
  if [ "$space" = devel ]; then pkgdir="$ws/src/miro_rl"; else pkgdir="$ws/install/share/miro_rl"; fi
  [ "$(rospack find miro_rl)" = "$pkgdir" ] || fail "$space: rospack find miro_rl gave '$(rospack find miro_rl 2>&1)', not $pkgdir"
  for m in miro_rl_msgs miro2_msg hri_msgs; do rospack find "$m" >/dev/null || fail "$space: rospack find $m"; done
  ok "$space: rospack find miro_rl, miro_rl_msgs, miro2_msg, hri_msgs"
  for m in "${msgs[@]}"; do
    grep -q . <<<"$(rosmsg show "$m")" || fail "$space: rosmsg show $m"
  done
  # The Python classes (for rostopic, rospy), with the md5 genmsg computes from the .msg files of
  # the packages rospack finds (what rosmsg shows).
  /usr/bin/python3 - "${msgs[@]}" <<'PY' || fail "$space: the Python classes of the messages"
import importlib, sys
import genmsg, genmsg.gentools, genmsg.msg_loader, rospkg
rp = rospkg.RosPack()
search = {p: [rp.get_path(p) + "/msg"] for p in ("std_msgs", "sensor_msgs", "geometry_msgs", "nav_msgs", "miro_rl_msgs", "miro2_msg", "hri_msgs")}
for m in sys.argv[1:]:
    pkg, name = m.split("/")
    cls = getattr(importlib.import_module(pkg + ".msg"), name)
    ctx = genmsg.MsgContext.create_default()
    spec = genmsg.msg_loader.load_msg_by_type(ctx, m, search)
    genmsg.msg_loader.load_depends(ctx, spec, search)
    md5 = genmsg.gentools.compute_md5(ctx, spec)
    if cls._md5sum != md5:
        sys.exit(f"{m}: Python class md5 {cls._md5sum}, the .msg file's {md5}")
PY
  ok "$space: rosmsg show and the Python class (md5 checked) of ${#msgs[@]} messages"
  for m in "${srvs[@]}"; do
    grep -q -- '---' <<<"$(rossrv show "$m")" || fail "$space: rossrv show $m"
    /usr/bin/python3 -c "import ${m%/*}.srv as s; s.${m#*/}" || fail "$space: Python class of $m"
  done
  ok "$space: rossrv show and the Python class of ${srvs[*]}"
  for n in "${nodes[@]}"; do [ -x "$ws/$space/lib/miro_rl/$n" ] || fail "$space: no lib/miro_rl/$n"; done
  [ -x "$ws/$space/bin/miro-rl" ] || fail "$space: no bin/miro-rl"
  ok "$space: lib/miro_rl/{${nodes[*]}} and bin/miro-rl"
  if [ -s "${MIRO_RL_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/miro_rl}/models/dlib_face_recognition_resnet_model_v1.dat" ]; then
    [ -s "$ws/$space/share/miro_rl/models/dlib_face_recognition_resnet_model_v1.dat" ] || fail "$space: no share/miro_rl/models"
    "$ws/$space/bin/miro-rl" face detect --help >/dev/null 2>&1 || true
    ok "$space: dlib's models in share/miro_rl/models"
  fi
  local f a listed
  for f in suite.launch mock.launch robot.launch; do
    listed="$(roslaunch --ros-args miro_rl "$f" 2>&1)" || fail "$space: roslaunch --ros-args miro_rl $f: $listed"
    for a in ${launch_args[$f]}; do
      grep -Eq "^  $a( \(default|:)" <<<"$listed" || fail "$space: $f does not declare the arg $a"
    done
  done
  ok "$space: roslaunch --ros-args of suite.launch, mock.launch and robot.launch: every expected arg"
}

master_up() { rosparam list; }
start_master() {
  start_bg "$tmp/roscore.log" roscore -p "$port"
  wait_for 20 "roscore on port $port" master_up
}
stop_last() { # stops the last process group started (SIGINT, then SIGKILL after 5 s)
  local p
  p="$(tail -n 1 "$tmp/pgids")"
  kill -INT -- "-$p" 2>/dev/null || true
  for _ in $(seq 50); do kill -0 -- "-$p" 2>/dev/null || break; sleep 0.1; done
  kill -KILL -- "-$p" 2>/dev/null || true
  sed -i '$d' "$tmp/pgids"
}
# A node started with private params from a YAML: they reach the parameter server and the node runs
# with them (battery_learner: a 5 Hz status, a seed, its tables in the temp folder).
cat >"$tmp/params.yaml" <<EOF
status_rate: 5.0
seed: 7
save_period: 30
data_dir: $tmp/data
EOF
check_params() { # space how
  local space="$1" ns="/catkin_check_$1"
  if [ "$2" = roslaunch ]; then
    cat >"$tmp/params.launch" <<EOF
<launch>
  <group ns="$ns">
    <node pkg="miro_rl" type="battery_learner" name="battery_learner" output="screen">
      <rosparam file="\$(find miro_rl)/config/energy.yaml" command="load"/>
      <rosparam file="$tmp/params.yaml" command="load"/>
    </node>
  </group>
</launch>
EOF
    start_bg "$tmp/node_$space.log" roslaunch "$tmp/params.launch"
  else
    rosparam load "$(rospack find miro_rl)/config/energy.yaml" "$ns/battery_learner"
    rosparam load "$tmp/params.yaml" "$ns/battery_learner"
    start_bg "$tmp/node_$space.log" env ROS_NAMESPACE="$ns" rosrun miro_rl battery_learner
  fi
  wait_for 20 "$space: battery_learner ($2) publishes $ns/energy/status" \
    timeout 10 rostopic echo -n 1 "$ns/energy/status/episodes"
  [ "$(rosparam get "$ns/battery_learner/status_rate")" = 5.0 ] || fail "$space: rosparam get $ns/battery_learner/status_rate"
  [ "$(rosparam get "$ns/battery_learner/seed")" = 7 ] || fail "$space: rosparam get $ns/battery_learner/seed"
  rosparam get "$ns/battery_learner/energy/learning/discount" >/dev/null || fail "$space: rosparam get of energy/learning/discount"
  stop_last
  grep -q 'ERROR\|panicked' "$tmp/node_$space.log" && { cat "$tmp/node_$space.log" >&2; fail "$space: battery_learner logged an error"; }
  ok "$space: battery_learner started by $2 with private params from a YAML; rosparam get reads them"
}

# The whole suite from the workspace: roslaunch miro_rl mock.launch, the vision node finding dlib's
# models in devel/share/miro_rl/models (no MIRO_RL_PREFIX, no MIRO_RL_MODELS here).
check_mock() {
  local ns=/catkin_check_mock
  start_bg "$tmp/mock_launch.log" roslaunch miro_rl mock.launch robot:=catkin_check_mock data_dir:="$tmp/mock_data" \
    output:=screen respawn:=false
  wait_for 40 "mock.launch: $ns/energy/decision" timeout 10 rostopic echo -n 1 "$ns/energy/decision/action"
  wait_for 40 "mock.launch: the vision node's $ns/vision/status" timeout 10 rostopic echo -n 1 "$ns/vision/status/header"
  stop_last
  ok "roslaunch miro_rl mock.launch from devel: energy decisions, and the vision node running on the models it found"
}
(
  check_space devel
  start_master
  check_params devel roslaunch
  check_mock
  stop_last
) || exit 1
(
  check_space install
  start_master
  check_params install rosrun
  stop_last
) || exit 1

# The MiRo MDK's miro2_msg (a fake: our two messages and one more, MdkOnly) is on the paths before
# env.sh is sourced: env.sh must leave it visible, and our nodes still run.
mdk="$tmp/mdk"
mkdir -p "$mdk/share/miro2_msg/msg" "$mdk/lib/python3/dist-packages/miro2_msg/msg"
touch "$mdk/.catkin"
cp "$root/msg/miro2_msg/package.xml" "$mdk/share/miro2_msg/"
cp "$root"/msg/miro2_msg/msg/*.msg "$mdk/share/miro2_msg/msg/"
printf 'string mdk_only\n' >"$mdk/share/miro2_msg/msg/MdkOnly.msg"
genpy="$(compgen -G /usr/lib/genpy/genmsg_py.py || compgen -G '/opt/ros/*/lib/genpy/genmsg_py.py' | head -n1)"
inc=(-Imiro2_msg:"$mdk/share/miro2_msg/msg")
for s in std_msgs sensor_msgs geometry_msgs nav_msgs; do
  for d in /usr/share /opt/ros/*/share; do [ -d "$d/$s/msg" ] && inc+=("-I$s:$d/$s/msg") && break; done
done
/usr/bin/python3 "$genpy" -p miro2_msg "${inc[@]}" -o "$mdk/lib/python3/dist-packages/miro2_msg/msg" "$mdk"/share/miro2_msg/msg/*.msg
/usr/bin/python3 "$genpy" --initpy -p miro2_msg -o "$mdk/lib/python3/dist-packages/miro2_msg/msg"
: >"$mdk/lib/python3/dist-packages/miro2_msg/__init__.py"
(
  export ROS_PACKAGE_PATH="$mdk/share${orig_rpp:+:$(without_prefix "$orig_rpp")}"
  export CMAKE_PREFIX_PATH="$mdk${orig_cpp:+:$(without_prefix "$orig_cpp")}"
  export PYTHONPATH="$mdk/lib/python3/dist-packages${orig_pp:+:$(without_prefix "$orig_pp")}"
  export MIRO_RL_PREFIX="$prefix"
  # shellcheck source=env.sh
  source "$here/env.sh"
  [ "$MIRO_RL_MIRO2_MSG" = "$mdk/share/miro2_msg" ] || fail "env.sh: MIRO_RL_MIRO2_MSG=$MIRO_RL_MIRO2_MSG, not the MDK's"
  [ "$(rospack find miro2_msg)" = "$mdk/share/miro2_msg" ] || fail "env.sh: rospack find miro2_msg: $(rospack find miro2_msg 2>&1)"
  grep -q mdk_only <<<"$(rosmsg show miro2_msg/MdkOnly)" || fail "env.sh: rosmsg show miro2_msg/MdkOnly (the MDK's) after env.sh"
  /usr/bin/python3 -c 'from miro2_msg.msg import MdkOnly, BatteryState; from miro_rl_msgs.msg import EnergyStatus' \
    || fail "env.sh: Python import of the MDK's miro2_msg.msg.MdkOnly (and our miro_rl_msgs) after env.sh"
  # Our nodes (their types compiled in) against the MDK's Python classes: the mock's battery
  # received with the MDK's miro2_msg/BatteryState, the learner's status with our EnergyStatus.
  start_master
  start_bg "$tmp/mdk_mock.log" env ROS_NAMESPACE=/mdk_check rosrun miro_rl mock_miro _robot:=mdk_check
  start_bg "$tmp/mdk_learner.log" env ROS_NAMESPACE=/mdk_check rosrun miro_rl battery_learner _data_dir:="$tmp/mdk_data" \
    _robot:=mdk_check
  wait_for 30 "mock_miro's sensors/battery received as the MDK's miro2_msg/BatteryState" \
    timeout 10 rostopic echo -n 1 /mdk_check/sensors/battery/voltage
  wait_for 30 "battery_learner's energy/status with the MDK's miro2_msg on the paths" \
    timeout 10 rostopic echo -n 1 /mdk_check/energy/status/level
  exit 0
) || exit 1
ok "env.sh with an MDK miro2_msg first: rosmsg and Python see the MDK's (MdkOnly), ours stays off the paths"
ok "our nodes run beside the MDK's miro2_msg: mock_miro's battery read with its BatteryState, battery_learner's status"
(
  export MIRO_RL_PREFIX="$prefix"
  # shellcheck source=env.sh
  source "$here/env.sh" # no MDK: ours is there, last
  [ "$MIRO_RL_MIRO2_MSG" = "$prefix/fallback/share/miro2_msg" ] || fail "env.sh without the MDK: MIRO_RL_MIRO2_MSG=$MIRO_RL_MIRO2_MSG"
  [ "${ROS_PACKAGE_PATH##*:}" = "$prefix/fallback/share" ] || fail "env.sh without the MDK: our miro2_msg is not last on ROS_PACKAGE_PATH"
  grep -q voltage <<<"$(rosmsg show miro2_msg/BatteryState)" || fail "env.sh without the MDK: rosmsg show miro2_msg/BatteryState"
  /usr/bin/python3 -c 'from miro2_msg.msg import BatteryState, sensors_package' || fail "env.sh without the MDK: Python miro2_msg"
) || exit 1
ok "env.sh without an MDK: our miro2_msg is found, last on the paths"
# catkin: our miro2_msg in a workspace over the MDK's is refused at configure time, with advice.
mkdir -p "$tmp/ws_mdk/src"
ln -s "$root/msg/miro2_msg" "$tmp/ws_mdk/src/miro2_msg"
if (cd "$tmp/ws_mdk" && CMAKE_PREFIX_PATH="$mdk${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" \
  catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 cmake_check_build_system >"$tmp/ws_mdk.log" 2>&1); then
  fail "catkin_make built our miro2_msg over the MDK's"
fi
grep -q 'miro2_msg is already installed in' "$tmp/ws_mdk.log" || { tail -n 20 "$tmp/ws_mdk.log" >&2; fail "catkin_make over the MDK failed for another reason"; }
ok "catkin refuses our miro2_msg in a workspace over the MDK's"
echo "catkin-check: $(passed) passed, 0 failed ($((SECONDS - t0)) s)"
