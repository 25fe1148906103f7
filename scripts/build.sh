#!/usr/bin/env bash
# Configures and builds pldm with plain CMake into build/ (catkin devel space in <repo>/devel).
# Usage: scripts/build.sh [--tests]
# Environment: PLDM_BUILD_DIR (another build folder; its devel space is inside it), PLDM_SANITIZE (e.g.
# address,undefined: every target built with those sanitizers), PLDM_BUILD_TYPE (default Release).
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$PLDM_ROOT"
cmake -S . -B "$PLDM_BUILD_DIR" -DCMAKE_BUILD_TYPE="${PLDM_BUILD_TYPE:-Release}" -DPLDM_SANITIZE="${PLDM_SANITIZE:-}"
cmake --build "$PLDM_BUILD_DIR" -j"$(nproc)"
if [ "${1:-}" = "--tests" ]; then
  cmake --build "$PLDM_BUILD_DIR" --target tests -j"$(nproc)"
fi
