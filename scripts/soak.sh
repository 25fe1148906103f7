#!/usr/bin/env bash
# Long-running checks that are not in the default suite (run after scripts/build.sh --tests).
# Usage: scripts/soak.sh trainer [N]  20 SIGKILLs at random moments of one training run, each resumed; the final
#                                     weights and logged losses must equal an uninterrupted run's (about 30 s; the
#                                     default suite runs it once, N repeats it)
#        scripts/soak.sh controller [S]  S seconds (default 600) of goal changes, avoid-target and observation
#                                     floods and checkpoint swaps every 10 s against two_rooms_sim + pldm_controller
#                                     as the launch files start them (test/ros/controller_soak.cpp says what it
#                                     measures); the report is build/soak/controller_soak.json
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$PLDM_ROOT"
pldm_source_devel
case "${1:-}" in
  trainer)
    "$(pldm_devel_dir)/lib/pldm/test_learning" --gtest_filter='TrainerSoak.*' --gtest_repeat="${2:-1}" ;;
  controller)
    dir="$PLDM_ROOT/build/soak"
    mkdir -p "$dir"
    # Two different small models to swap between: the controller rostests' model, and the same run stopped early.
    for run in a:600 b:300; do
      name="${run%%:*}"
      test -f "$dir/$name/checkpoint.pt" || "$(pldm_devel_dir)/lib/pldm/pldm_train" \
        --config test/ros/ros_test_train.yaml --output "$dir/$name" --max-steps "${run##*:}" --threads 1 >/dev/null
    done
    rm -f "$dir/controller_soak.json"
    # A master of its own, so a soak beside a test run does not share one.
    ROS_MASTER_URI=http://localhost:11391 roslaunch --port 11391 "$PLDM_ROOT/test/ros/controller_soak.launch" \
      checkpoints:="$dir/a/checkpoint.pt,$dir/b/checkpoint.pt" duration:="${2:-600}" \
      report:="$dir/controller_soak.json" >"$dir/controller_soak.log" 2>&1 || true
    test -f "$dir/controller_soak.json" || { echo "no report: see $dir/controller_soak.log" >&2; exit 1; }
    cat "$dir/controller_soak.json"
    grep -q '"passed": true' "$dir/controller_soak.json" ;;
  *)
    echo "usage: scripts/soak.sh trainer [N] | controller [seconds]" >&2; exit 2 ;;
esac
