#!/usr/bin/env bash
# ctest: maze_experiment.launch end to end, small: from an empty folder it trains a model (50 steps, through the
# trainer action), runs 2 trials on the held-out layout eval_40 #4, writes the report and its PNG, and records the bag.
# Usage: run_maze_experiment.sh <output dir>. Runs its own master on a random port (never 11311).
set -eo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/experiment_test_lib.sh"
pldm_test_setup "$1"
pldm_test_launch 280 maze_experiment.launch episodes:=2 max_steps:=30 layout:=eval_40:4 train_max_steps:=50 rate:=10
pldm_test_check_outputs
python3 - "$out/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["episodes"] == 2, r["episodes"]
ts = r["episode_results"]
assert len(ts) == 2 and all(t["layout"] == ts[0]["layout"] and len(t["path"]) >= 2 for t in ts), ts
assert ts[0]["layout"].split("\\")[1:5] == ["#OOOO#", "##O#O#", "##O#O#", "#OOOO#"], ts[0]["layout"]  # eval_40 #4
assert 0.0 <= r["success_rate"] <= 1.0 and r["replan_calls"] > 0, r
assert r["env"] == "point_maze" and r["trials_mode"] == "layout" and r["runs"][0]["episodes"] == 2, r.keys()
print("report ok:", r["success_rate"], r["replan_ms_median"])
PY
pldm_test_check_bag /odom /applied_cmd /observation /cmd_accel /point_maze_sim/layout /pldm_controller/status
echo "maze experiment ok: $out"
