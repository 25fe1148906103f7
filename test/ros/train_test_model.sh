#!/usr/bin/env bash
# ctest fixture: trains a small model the rostests use, from scratch on every run.
# Usage: train_test_model.sh <pldm_train binary> <output dir> [config in test/ros/, default ros_test_train.yaml]
# (ros_test_train.yaml: the Two-Rooms controller tests' model, ~30 s; maze_test_train.yaml: the maze's, ~2 min;
# ros_policy_train.yaml: the policy test's GCIQL, ~1 min).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
rm -rf "$2"
"$1" --config "$here/${3:-ros_test_train.yaml}" --output "$2" --threads 1 >/dev/null
test -f "$2/checkpoint.pt"
# A world model's fixture trains a probe too (the policy's has none).
if grep -q "^probe:" "$here/${3:-ros_test_train.yaml}"; then test -f "$2/probe.pt"; fi
echo "trained $2/checkpoint.pt"
