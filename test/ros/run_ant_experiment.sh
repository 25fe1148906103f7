#!/usr/bin/env bash
# ctest: ant_experiment.launch end to end, small: from an empty folder it trains a model (30 steps, through the
# trainer action, on the Ant fixture's dataset), runs 2 short trials, writes the report and its PNG, and records
# the bag. Usage: run_ant_experiment.sh <output dir> <the pldm_ros_ant_test_model fixture's folder>.
set -eo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/experiment_test_lib.sh"
pldm_test_setup "$1"
fixture="$2"
mkdir -p "$out"
sed "s|dataset: dataset.npz|dataset: $fixture/dataset.npz|" "$(dirname "${BASH_SOURCE[0]}")/ant_test_train.yaml" \
  > "$1.train.yaml"
pldm_test_launch 280 ant_experiment.launch train_config:="$1.train.yaml" train_max_steps:=30 episodes:=2 \
  max_steps:=15 num_samples:=32 horizon:=8
pldm_test_check_outputs
python3 - "$out/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["env"] == "ant_umaze" and r["episodes"] == 2, r
ts = r["episode_results"]
assert len(ts) == 2 and all(len(t["path"]) >= 2 for t in ts), ts
assert [t["group"] for t in ts] == ["A", "B"], [t.get("group") for t in ts]
assert 0.0 <= r["success_rate"] <= 1.0 and r["replan_calls"] > 0, r
print("report ok:", r["success_rate"], r["replan_ms_median"])
PY
pldm_test_check_bag /odom /joint_states /applied_effort /effort_cmd /pldm_controller/status
echo "ant experiment ok: $out"
