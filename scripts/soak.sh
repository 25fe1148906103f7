#!/usr/bin/env bash
# Long-running checks that are not in the default suite (run after scripts/build.sh --tests).
# Usage: scripts/soak.sh trainer [N]  20 SIGKILLs at random moments of one training run, each resumed; the final
#                                     weights and logged losses must equal an uninterrupted run's (about 30 s; the
#                                     default suite runs it once, N repeats it)
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$PLDM_ROOT"
pldm_source_devel
case "${1:-}" in
  trainer)
    "$(pldm_devel_dir)/lib/pldm/test_learning" --gtest_filter='TrainerSoak.*' --gtest_repeat="${2:-1}" ;;
  *)
    echo "usage: scripts/soak.sh trainer" >&2; exit 2 ;;
esac
