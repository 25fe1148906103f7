#!/usr/bin/env bash
# Installs dependencies, builds everything including the tests, and runs every test (gtest suites through ctest).
# Exits non-zero if any test fails.
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$PLDM_ROOT"
pldm_sudo bash scripts/install_deps.sh
bash scripts/build.sh --tests
pldm_source_devel
cd "$PLDM_BUILD_DIR"
ctest --output-on-failure
