#!/usr/bin/env bash
# ctest: the README's main command end to end, small: two_rooms_experiment.launch from an empty folder trains a model
# (50 steps, through the trainer action), runs 2 episodes, writes the report and its PNG, and records the bag.
# Usage: run_experiment.sh <output dir>. Runs its own master on a random port (never 11311).
set -eo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/experiment_test_lib.sh"
pldm_test_setup "$1"
pldm_test_launch 240 two_rooms_experiment.launch episodes:=2 max_steps:=20 train_max_steps:=50
pldm_test_check_outputs
python3 - "$out/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["episodes"] == 2, r["episodes"]
eps = r["runs"][0]["episode_results"]
assert len(eps) == 2 and all("path" in e and len(e["path"]) >= 2 for e in eps), eps
assert 0.0 <= r["success_rate"] <= 1.0
assert r["env"] == "two_rooms" and len(r["episode_results"]) == 2 and "geometry" in r and "metres_per_pixel" in r, r.keys()
print("report ok:", r["success_rate"], r["replan_ms_median"])
PY
pldm_test_check_bag /odom /applied_cmd /observation /cmd_vel /pldm_controller/status
echo "experiment ok: $out"
