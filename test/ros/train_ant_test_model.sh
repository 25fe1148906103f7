#!/usr/bin/env bash
# ctest fixture: the Ant controller rostest's model, from scratch on every run (about 20 s): a tiny SAC expert, a
# small explore dataset from it, a small PLDM model on that.
# Usage: train_ant_test_model.sh <devel bin dir> <output dir>
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
bin="$1"
out="$2"
rm -rf "$out"
mkdir -p "$out"
"$bin/pldm_ant_expert" train --config "$here/ant_test_expert.yaml" --output "$out/expert_run" >/dev/null 2>&1
cp "$out/expert_run/expert.pt" "$out/expert.pt"
cp "$here/ant_test_data.yaml" "$out/data.yaml"
"$bin/pldm_generate" --config "$out/data.yaml" --output "$out/dataset.npz" >/dev/null 2>&1
sed "s|dataset: dataset.npz|dataset: $out/dataset.npz|" "$here/ant_test_train.yaml" > "$out/train.yaml"
"$bin/pldm_train" --config "$out/train.yaml" --output "$out/model" --threads 1 >/dev/null 2>&1
test -f "$out/model/checkpoint.pt"
echo "trained $out/model/checkpoint.pt"
