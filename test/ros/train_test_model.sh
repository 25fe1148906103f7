#!/usr/bin/env bash
# ctest fixture: trains the small model the controller rostests use (test/ros/ros_test_train.yaml, ~30 s).
# Usage: train_test_model.sh <pldm_train binary> <output dir>. Retrains from scratch every run.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
rm -rf "$2"
"$1" --config "$here/ros_test_train.yaml" --output "$2" --threads 1 >/dev/null
test -f "$2/checkpoint.pt" && test -f "$2/probe.pt"
echo "trained $2/checkpoint.pt"
