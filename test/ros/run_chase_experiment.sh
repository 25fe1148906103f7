#!/usr/bin/env bash
# ctest: chase_experiment.launch end to end with the rostests' small model ($PLDM_TEST_MODEL) at a slow chaser
# (0.5 px per step), the chaser starting 8 to 16 px away in the robot's room: the controller keeps the robot away
# for 100 steps in most seeded episodes, a robot with no controller is caught in every one, and the report, its
# PNG and the bag are written. Usage: run_chase_experiment.sh <output dir>. Runs its own master on a random port.
set -eo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/experiment_test_lib.sh"
: "${PLDM_TEST_MODEL:?the ctest fixture pldm_ros_test_model sets it}"
root="$1"
rm -rf "$root" && mkdir -p "$root"
chase_args=(checkpoint:="$PLDM_TEST_MODEL" chaser_speed:=0.5 starts:=same_room max_steps:=100 seed:=7)

pldm_test_setup "$root/controller"
pldm_test_launch 200 chase_experiment.launch episodes:=5 "${chase_args[@]}"
test -f "$out/report.png" || { echo "no report.png"; exit 1; }
pldm_test_check_bag /odom /cmd_vel /chaser/pose /pldm_controller/status
controller_report="$out/report.json"

pldm_test_setup "$root/none"
pldm_test_launch 120 chase_experiment.launch episodes:=2 controller:=false record:=false "${chase_args[@]}"
python3 - "$controller_report" "$out/report.json" <<'PY'
import json, sys
kept, none = (json.load(open(p)) for p in sys.argv[1:])
for r, n in ((kept, 5), (none, 2)):
    assert r["objective"] == "avoid" and r["episodes"] == n, (r["objective"], r["episodes"])
    for e in r["episode_results"]:
        assert "min_distance" in e and "steps_to_failure" in e and e["success"] == (e["steps_to_failure"] < 0), e
    assert len(r["runs"][0]["mean_distance_by_step"]) == 101, len(r["runs"][0]["mean_distance_by_step"])
eps = kept["episode_results"]
assert all(len(e["target_path"]) == 101 for e in eps[:2]), "the chaser's path is recorded with every step"
escaped = sum(e["success"] for e in eps)
print("with the controller: escaped", escaped, "of 5, min distances", [round(e["min_distance"], 2) for e in eps])
assert escaped >= 3, "the controller must keep the robot away in most episodes"
assert kept["replan_ms_median"] > 0, "the controller's re-plans are timed"
caught = [e["steps_to_failure"] for e in none["episode_results"]]
print("with no controller: caught at steps", caught)
assert all(s >= 0 for s in caught), "a robot with no controller must be caught"
assert none["method"] == "zero"
PY
echo "chase experiment ok: $root"
