#!/usr/bin/env bash
# The test command (README, .ci/run): installs what is missing, builds the release preset and
# runs every test, rebuilds with ASan+UBSan and runs the unit tests again, then runs each
# libFuzzer target for FUZZ_SECONDS (default 60).
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ_SECONDS="${FUZZ_SECONDS:-60}"
JOBS="${JOBS:-$(nproc)}"

step() { printf '\n==== %s\n' "$*"; }

step "setup"
# The browser group: chromium for the web report's headless browser test.
bash scripts/setup.sh browser

step "release build"
cmake --preset release >/dev/null
cmake --build --preset release -j "$JOBS"

step "all tests (release)"
ctest --preset release -j "$JOBS"

step "unit tests under ASan + UBSan"
cmake --preset asan >/dev/null
cmake --build --preset asan -j "$JOBS" --target furrow_unit_tests
# Slow physics tests are left to the release run; the sanitizers look at the same code paths.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --preset asan -j "$JOBS" -E 'Slow'

step "fuzzing (${FUZZ_SECONDS} s per target)"
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$JOBS"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fuzz_failed=0
for target in decoder layout; do
  mkdir -p "$work/$target"
  cp fuzz/corpus/"$target"/* "$work/$target/"
  if ./build/fuzz/fuzz/fuzz_"$target" -max_total_time="$FUZZ_SECONDS" -print_final_stats=1 \
       -artifact_prefix="$work/" "$work/$target" >"$work/$target.log" 2>&1; then
    echo "fuzz_$target: $(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$work/$target.log" | grep -Eo '[0-9]+$') inputs, no crash, leak or sanitizer report"
  else
    echo "fuzz_$target: FAILED"; tail -40 "$work/$target.log"; fuzz_failed=1
  fi
done
[ "$fuzz_failed" -eq 0 ] || { echo "0 passed, 1 failed"; exit 1; }
echo "fuzzing: 2 passed, 0 failed"
