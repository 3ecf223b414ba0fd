#!/usr/bin/env bash
# Times one pass of a preset at each of the study's depths and compares the steady draft with
# the study's simulated values (Table 2). The bed is built (or read from the cache) first and
# timed apart, so the pass times are the solver's alone.
#
#   bench/sim/study.sh BUILD_DIR PRESET [OUT_DIR] [THREADS]
#   bench/sim/study.sh build/release quick /tmp/furrow-study
#   bench/sim/study.sh build/release bench/sim/presets/quick-wet.json   (a preset file)
set -euo pipefail
build=${1:?build dir}; preset=${2:?preset}; name=$(basename "$preset" .json)
out=${3:-/tmp/furrow-study-$name}; threads=${4:-0}
furrow="$build/app/furrow"
mkdir -p "$out"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(cut -d' ' -f1-3 /proc/loadavg)"
declare -A study=([180]=2750 [220]=3630 [260]=5040)
printf '| depth / mm | steady draft / N | sd / N | range / N | steady from / s | levels off (trend share) | study simulated / N | difference | pass wall time / s |\n'
printf '|---|---|---|---|---|---|---|---|---|\n'
files=()
for d in 180 220 260; do
  "$furrow" sim --depth-mm "$d" --speed-mps 1 --preset "$preset" --threads "$threads" --no-progress \
    --out "$out/$name-$d.h5" --json > "$out/$name-$d.json"
  files+=("$out/$name-$d.h5")
  python3 - "$out/$name-$d.json" "${study[$d]}" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); ref = float(sys.argv[2])
pass_s = s["wall_time_s"] - (0 if s["bed"]["from_cache"] else s["bed"]["build_wall_time_s"])
print("| %d | %.0f | %.0f | %.0f | %.3f | %s (%.3f) | %.0f | %+.1f %% | %.1f |" % (
    s["depth_mm"], s["steady_mean_n"], s["steady_std_n"], s["peak_to_peak_n"], s["steady_start_s"],
    "yes" if s["levels_off"] else "no", s["steady_trend_share"], ref,
    100 * (s["steady_mean_n"] - ref) / ref, pass_s))
PY
done
python3 - "$out/$name-180.json" <<'PY'
import json, sys
b = json.load(open(sys.argv[1]))["bed"]
print("\nbed: %d spheres, porosity %.4f, %d bonds, radii %.2f-%.2f mm, surface %.3f m, built in %.0f s%s" % (
    b["spheres"], b["porosity"], b["bonds"], 1e3 * b["radius_min_m"], 1e3 * b["radius_max_m"],
    b["surface_height_m"], b["build_wall_time_s"], " (this run read it from the cache)" if b["from_cache"] else ""))
PY
"$furrow" sim-plot --out "$out/$name-draft.svg" --title "preset $name: simulated draft at 180, 220, 260 mm, 1 m/s" "${files[@]}"
