#!/usr/bin/env bash
# Configures and builds pldm with plain CMake into build/ (catkin devel space in build/devel).
# Usage: scripts/build.sh [--tests]
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$PLDM_ROOT"
cmake -S . -B "$PLDM_BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
cmake --build "$PLDM_BUILD_DIR" -j"$(nproc)"
if [ "${1:-}" = "--tests" ]; then
  cmake --build "$PLDM_BUILD_DIR" --target tests -j"$(nproc)"
fi
