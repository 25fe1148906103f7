#!/usr/bin/env bash
# The main job: install dependencies, build, generate a Two-Rooms dataset, print its statistics and draw its
# trajectories, then run the paper's Two-Rooms protocol through ROS: roslaunch the experiment, which trains the
# shipped fast model from scratch through the trainer action (config/two_rooms/train/fast.yaml), drives the simulated
# robot through 100 medium episodes (start and goal in opposite rooms, eval seed 31337, which tuned nothing) with
# set_goal, records a bag and writes a report. About 20 minutes on 2 cores. Outputs go to output/two_rooms/
# (override with PLDM_OUTPUT=DIR, dataset size with PLDM_TRANSITIONS=N, episodes with PLDM_EPISODES=N;
# PLDM_SKIP_LAUNCH=1 skips the roslaunch part). PLDM_QUICK=1 runs the one-minute demo instead: a 600-step model and
# 10 easy episodes, in output/two_rooms_demo/.
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$PLDM_ROOT"
pldm_sudo bash scripts/install_deps.sh
bash scripts/build.sh
pldm_source_devel
QUICK="${PLDM_QUICK:-0}"
if [ "$QUICK" = "1" ]; then
  OUT="${PLDM_OUTPUT:-$PLDM_ROOT/output/two_rooms_demo}"
else
  OUT="${PLDM_OUTPUT:-$PLDM_ROOT/output/two_rooms}"
fi
mkdir -p "$OUT"
rosrun pldm pldm_generate --config "$PLDM_ROOT/config/two_rooms/datasets/good_quality.yaml" \
  --output "$OUT/good_quality.npz" --transitions "${PLDM_TRANSITIONS:-300000}" > "$OUT/generate.json"
rosrun pldm pldm_dataset_stats "$OUT/good_quality.npz" | tee "$OUT/stats.txt"
tail -n 1 "$OUT/stats.txt" > "$OUT/stats.json"
rosrun pldm pldm_plot dataset "$OUT/good_quality.npz" --stats "$OUT/stats.json" --out "$OUT/trajectories.png"
if [ "${PLDM_SKIP_LAUNCH:-0}" != "1" ]; then
  if [ "$QUICK" = "1" ]; then
    roslaunch pldm two_rooms_experiment.launch output:="$OUT/experiment"
  else
    # The fast model plans with the planner its results were measured with (it records config/two_rooms/eval/
    # fast.yaml's planner: 500 samples, horizon 96); the eval config supplies the episodes' other settings.
    roslaunch pldm two_rooms_experiment.launch output:="$OUT/experiment" \
      train_config:="$PLDM_ROOT/config/two_rooms/train/fast.yaml" \
      eval_config:="$PLDM_ROOT/config/two_rooms/eval/fast.yaml" \
      episodes:="${PLDM_EPISODES:-100}" level:=medium max_steps:=200 seed:=31337
  fi
  echo "experiment: $OUT/experiment/{report.json,report.png,experiment.bag}"
fi
echo "main job done: $OUT/{good_quality.npz,stats.json,trajectories.png}"
