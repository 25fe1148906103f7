#!/usr/bin/env bash
# Installs dependencies, builds everything including the tests, and runs every test (gtest suites through ctest).
# Exits non-zero if any test fails.
# Usage: scripts/test.sh                  the whole suite (CI runs exactly this)
#        scripts/test.sh --sanitize [RE]  the suites built with AddressSanitizer and UndefinedBehaviorSanitizer in
#                                         build/sanitize/ (ctest -R RE; default: every suite)
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$PLDM_ROOT"
pldm_sudo bash scripts/install_deps.sh
if [ "${1:-}" = "--sanitize" ]; then
  export PLDM_BUILD_DIR="$PLDM_ROOT/build/sanitize" PLDM_SANITIZE=address,undefined
  # Leaks are reported for our code only: libtorch and ROS keep process-lifetime allocations on purpose.
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
  export LSAN_OPTIONS="suppressions=$PLDM_ROOT/test/sanitize/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$PLDM_ROOT/test/sanitize/ubsan.supp"
fi
bash scripts/build.sh --tests
pldm_source_devel
cd "$PLDM_BUILD_DIR"
ctest --output-on-failure ${2:+-R "$2"}
if [ "${1:-}" != "--sanitize" ]; then
  # The clang build: every file loader fuzzed for 30 s, and GCC's random draws compared with clang's.
  bash "$PLDM_ROOT/scripts/fuzz.sh" 30
fi
