#!/usr/bin/env bash
# Headless rviz screenshot of the Two-Rooms sim and the controller (how docs/img/rviz_two_rooms.png was made).
# Usage: scripts/rviz_screenshot.sh CHECKPOINT [OUT.png] [GOAL_X GOAL_Y]
# Needs rviz, xvfb and imagemagick (sudo apt-get install -y rviz xvfb imagemagick; install_deps.sh --rviz installs
# rviz). Uses the workspace already sourced (ROS_PACKAGE_PATH names pldm), else this repo's devel space.
# Starts a roscore, launch/two_rooms_viz.launch, Xvfb and rviz (software GL), calls set_goal, then saves a
# screenshot every second for SHOTS (default 6) seconds as OUT-1.png ... and the first one as OUT; stops it all.
set -euo pipefail
source "$(dirname "$0")/common.sh"
ck="${1:?usage: rviz_screenshot.sh CHECKPOINT [OUT.png] [GOAL_X GOAL_Y]}"
out="${2:-rviz_two_rooms.png}"
gx="${3:-4.8}" gy="${4:-3.2}"
shots="${SHOTS:-6}"
mkdir -p "$(dirname "$out")"
if ! rospack find pldm >/dev/null 2>&1; then pldm_source_devel; fi
for tool in rviz Xvfb import; do
  command -v "$tool" >/dev/null || { echo "rviz_screenshot: $tool is not installed" >&2; exit 2; }
done
ck="$(readlink -f "$ck")"
logs="$(mktemp -d)"
pids=()
cleanup() { for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill "${pids[i]}" 2>/dev/null || true; done; }
trap cleanup EXIT

if ! rosnode list >/dev/null 2>&1; then
  roscore >"$logs/roscore.log" 2>&1 & pids+=($!)
  for _ in $(seq 30); do rosnode list >/dev/null 2>&1 && break; sleep 1; done
fi
roslaunch pldm two_rooms_viz.launch checkpoint:="$ck" >"$logs/launch.log" 2>&1 & pids+=($!)
display=":${PLDM_XVFB_DISPLAY:-99}"
Xvfb "$display" -screen 0 1280x900x24 >"$logs/xvfb.log" 2>&1 & pids+=($!)
sleep 3
DISPLAY="$display" LIBGL_ALWAYS_SOFTWARE=1 rviz -d "$(rospack find pldm)/rviz/two_rooms.rviz" >"$logs/rviz.log" 2>&1 &
pids+=($!)
for _ in $(seq 60); do rosservice list 2>/dev/null | grep -qx /pldm_controller/set_goal && break; sleep 1; done
sleep 12  # rviz start-up under software GL
rosservice call /pldm_controller/set_goal "goal: {header: {frame_id: map}, pose: {position: {x: $gx, y: $gy}}}"
for k in $(seq "$shots"); do
  sleep 1
  DISPLAY="$display" import -window root -crop 1200x800+0+0 +repage "${out%.png}-$k.png"
done
cp "${out%.png}-1.png" "$out"
echo "rviz_screenshot: wrote $out (and ${out%.png}-1..$shots.png); logs in $logs"
grep -E 'ERROR|WARN' "$logs/rviz.log" || echo "rviz_screenshot: rviz logged no warnings or errors"
