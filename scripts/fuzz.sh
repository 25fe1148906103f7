#!/usr/bin/env bash
# The clang build (test/fuzz/): runs every libFuzzer harness for SECONDS each (default 30) from its seed corpus,
# runs the torch-free suites (test/core, test/maze) under ASan and UBSan, then checks that the clang build draws the
# same random numbers as the GCC build (pldm_draw_hash). Prints one
# JSON line per harness; exits non-zero on a crash (the input is kept in build/fuzz/artifacts/) or a difference.
# Usage: scripts/fuzz.sh [SECONDS]        after scripts/build.sh --tests (the checkpoint harness links its libraries)
#        PLDM_FUZZ_BAG=1 scripts/fuzz.sh   also fuzz the bag reader (it finds rosbag's own bugs, see test/fuzz/README.md)
set -euo pipefail
source "$(dirname "$0")/common.sh"
cd "$PLDM_ROOT"
SECONDS_EACH="${1:-30}"
FUZZ_DIR="$PLDM_ROOT/build/fuzz"
DEVEL="$(pldm_devel_dir)"

mkdir -p "$FUZZ_DIR"
cmake -S test/fuzz -B "$FUZZ_DIR" -DCMAKE_CXX_COMPILER=clang++ -DPLDM_MAIN_LIB_DIR="$DEVEL/lib" \
  -DPLDM_MAIN_BIN_DIR="$DEVEL/lib/pldm" > "$FUZZ_DIR/configure.log" 2>&1 ||
  { cat "$FUZZ_DIR/configure.log"; exit 1; }
cmake --build "$FUZZ_DIR" -j"$(nproc)"

# Each run starts from a copy of the checked-in seeds (test/fuzz/corpus/), so the repository never changes.
rm -rf "$FUZZ_DIR/corpus" "$FUZZ_DIR/artifacts"
mkdir -p "$FUZZ_DIR/corpus" "$FUZZ_DIR/artifacts"
cp -r test/fuzz/corpus/. "$FUZZ_DIR/corpus/"
export LSAN_OPTIONS="suppressions=$PLDM_ROOT/test/sanitize/lsan.supp:print_suppressions=0"

status=0
for bin in "$FUZZ_DIR"/fuzz_*; do
  [ -x "$bin" ] || continue
  name="$(basename "$bin")"
  # rosbag itself reads past its buffers on some corrupt chunks (test/fuzz/README.md): fuzz_bag only on request.
  if [ "$name" = fuzz_bag ] && [ "${PLDM_FUZZ_BAG:-0}" != 1 ]; then
    echo "{\"harness\": \"fuzz_bag\", \"skipped\": \"PLDM_FUZZ_BAG=1 runs it\"}"
    continue
  fi
  corpus="$FUZZ_DIR/corpus/${name#fuzz_}"
  mkdir -p "$corpus"
  log="$FUZZ_DIR/$name.log"
  rc=0
  # A request over 1 GiB fails as std::bad_alloc (a loader must refuse it with its own error) rather than ending
  # the run: a corrupt length field must not bring a tool down.
  ASAN_OPTIONS="allocator_may_return_null=1:max_allocation_size_mb=1024" \
    "$bin" -max_total_time="$SECONDS_EACH" -max_len=32768 -print_final_stats=1 -rss_limit_mb=6144 -malloc_limit_mb=1048576 \
      -artifact_prefix="$FUZZ_DIR/artifacts/$name-" "$corpus" > "$log" 2>&1 || rc=$?
  runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  crashes="$(find "$FUZZ_DIR/artifacts" -name "$name-*" | wc -l)"
  echo "{\"harness\": \"$name\", \"seconds\": $SECONDS_EACH, \"executions\": ${runs:-0}, \"crashes\": $crashes, \"exit\": $rc}"
  if [ "$rc" -ne 0 ] || [ "$crashes" -ne 0 ]; then
    status=1
    tail -40 "$log"
  fi
done

# The torch-free suites built by clang with ASan and UBSan (a finding aborts the suite).
for suite in core maze; do
  if ! ASAN_OPTIONS="abort_on_error=1" UBSAN_OPTIONS="print_stacktrace=1" "$FUZZ_DIR/asan_test_$suite" \
      > "$FUZZ_DIR/asan_test_$suite.log" 2>&1; then
    status=1
    tail -40 "$FUZZ_DIR/asan_test_$suite.log"
  fi
  echo "{\"suite\": \"test_$suite\", \"sanitizers\": \"address,undefined\", \"result\": \"$(tail -1 "$FUZZ_DIR/asan_test_$suite.log" | tr -d '"')\"}"
done

gcc_hash="$("$DEVEL/lib/pldm/pldm_draw_hash" "$PLDM_ROOT")"
clang_hash="$("$FUZZ_DIR/pldm_draw_hash" "$PLDM_ROOT")"
if [ "$gcc_hash" = "$clang_hash" ]; then
  echo "{\"draws\": \"gcc and clang agree\", \"hashes\": $gcc_hash}"
else
  echo "draws differ between the GCC and the clang build:" >&2
  echo "  gcc:   $gcc_hash" >&2
  echo "  clang: $clang_hash" >&2
  status=1
fi
exit $status
