#!/usr/bin/env bash
# ctest: the README's main command end to end, small: two_rooms_experiment.launch from an empty folder trains a model
# (50 steps, through the trainer action), runs 2 episodes, writes the report and its PNG, and records the bag.
# Usage: run_experiment.sh <output dir>. Runs its own master on a random port (never 11311).
set -eo pipefail
out="$1"
rm -rf "$out"
port=$((20000 + RANDOM % 20000))
export ROS_MASTER_URI=http://localhost:$port ROS_HOSTNAME=localhost
timeout 240 roslaunch -p "$port" pldm two_rooms_experiment.launch output:="$out" episodes:=2 max_steps:=20 \
  train_max_steps:=50 > "$out.log" 2>&1 || { tail -40 "$out.log"; echo "roslaunch failed"; exit 1; }
test -f "$out/model/checkpoint.pt" || { echo "no trained checkpoint"; exit 1; }
test -f "$out/report.png" || { echo "no report.png"; exit 1; }
python3 - "$out/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["episodes"] == 2, r["episodes"]
eps = r["runs"][0]["episode_results"]
assert len(eps) == 2 and all("path" in e and len(e["path"]) >= 2 for e in eps), eps
assert 0.0 <= r["success_rate"] <= 1.0
print("report ok:", r["success_rate"], r["replan_ms_median"])
PY
info="$(rosbag info "$out/experiment.bag")"
for topic in /odom /applied_cmd /observation /cmd_vel /pldm_controller/status; do
  grep -q " $topic " <<< "$info" || { echo "$info"; echo "the bag lacks $topic"; exit 1; }
done
echo "experiment ok: $out"
