#!/usr/bin/env bash
# The main job: install dependencies, build, generate a Two-Rooms dataset, print its statistics and draw its
# trajectories, then roslaunch the Two-Rooms experiment (train a model through the trainer action, reach goals
# through set_goal, record a bag, write a report). Outputs go to output/two_rooms_demo/ (override with
# PLDM_OUTPUT=DIR, dataset size with PLDM_TRANSITIONS=N; PLDM_SKIP_LAUNCH=1 skips the roslaunch part).
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$PLDM_ROOT"
pldm_sudo bash scripts/install_deps.sh
bash scripts/build.sh
pldm_source_devel
OUT="${PLDM_OUTPUT:-$PLDM_ROOT/output/two_rooms_demo}"
mkdir -p "$OUT"
rosrun pldm pldm_generate --config "$PLDM_ROOT/config/two_rooms/datasets/good_quality.yaml" \
  --output "$OUT/good_quality.npz" --transitions "${PLDM_TRANSITIONS:-300000}" > "$OUT/generate.json"
rosrun pldm pldm_dataset_stats "$OUT/good_quality.npz" | tee "$OUT/stats.txt"
tail -n 1 "$OUT/stats.txt" > "$OUT/stats.json"
rosrun pldm pldm_plot dataset "$OUT/good_quality.npz" --stats "$OUT/stats.json" --out "$OUT/trajectories.png"
if [ "${PLDM_SKIP_LAUNCH:-0}" != "1" ]; then
  roslaunch pldm two_rooms_experiment.launch output:="$OUT/experiment"
  echo "experiment: $OUT/experiment/{report.json,report.png,experiment.bag}"
fi
echo "main job done: $OUT/{good_quality.npz,stats.json,trajectories.png}"
