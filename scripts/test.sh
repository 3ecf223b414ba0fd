#!/usr/bin/env bash
# The test command (README, .ci/run): installs what is missing, builds the release preset and
# runs every test, rebuilds with ASan+UBSan and runs the unit tests again, then runs each
# libFuzzer target for FUZZ_SECONDS (default 6: CI is kept under 30 minutes), two at a time.
# Under the sanitizers, the thread-count and energy-of-waking variants of the resting and window
# tests are left out (72 s of the stage's 245; they check determinism and physics, which the
# release stage runs, and their code paths run under the sanitizers in the other tests of the
# same suites).
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ_SECONDS="${FUZZ_SECONDS:-6}"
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

step "unit tests under ASan + UBSan (clang; the fuzz targets are built on the same libraries)"
cmake --preset asan >/dev/null
cmake --build --preset asan -j "$JOBS" --target furrow_unit_tests furrow_fuzz_targets
# Slow physics tests are left to the release run; the sanitizers look at the same code paths.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --preset asan -j "$JOBS" -E 'Slow|TheThreadCountChangesNothing|WakingCreatesNoEnergy'

step "fuzzing (${FUZZ_SECONDS} s per target, two at a time)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mapfile -t targets < build/asan/fuzz-targets.txt
# Runs one target on a copy of its seed corpus; its log and status land in $work.
fuzz_one() {
  local target=$1 name=${1#fuzz_}
  mkdir -p "$work/$name"
  cp fuzz/corpus/"$name"/* "$work/$name/"
  # The result validator runs under a 64 MiB budget: an allocation past 256 MiB is a finding.
  local extra=()
  [ "$target" = fuzz_result ] && extra=(-malloc_limit_mb=256)
  if ./build/asan/fuzz/"$target" -max_total_time="$FUZZ_SECONDS" -print_final_stats=1 "${extra[@]}" \
       -artifact_prefix="$work/$target-" "$work/$name" >"$work/$target.log" 2>&1; then
    echo ok >"$work/$target.status"
  else
    echo failed >"$work/$target.status"
  fi
}
for ((i = 0; i < ${#targets[@]}; i += 2)); do
  fuzz_one "${targets[i]}" &
  if ((i + 1 < ${#targets[@]})); then fuzz_one "${targets[i + 1]}" & fi
  wait
done
fuzz_failed=0
for target in "${targets[@]}"; do
  if [ "$(cat "$work/$target.status")" = ok ]; then
    echo "$target: $(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$work/$target.log" | grep -Eo '[0-9]+$') inputs, no crash, leak or sanitizer report"
  else
    echo "$target: FAILED"; tail -40 "$work/$target.log"; fuzz_failed=$((fuzz_failed + 1))
  fi
done
[ "$fuzz_failed" -eq 0 ] || { echo "fuzzing: $((${#targets[@]} - fuzz_failed)) passed, $fuzz_failed failed"; exit 1; }
echo "fuzzing: ${#targets[@]} passed, 0 failed"
