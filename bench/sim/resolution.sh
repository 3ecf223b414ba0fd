#!/usr/bin/env bash
# The resolution study (docs/subsoiler.md, "Resolution study"): the draft of one cohesive soil at
# one depth on beds whose band along the tool's path is finer by each factor, replicas on
# independent beds (seeds), and the steady means with their standard errors; then, optionally,
# the deep pass in a bin twice as wide. A soil whose strength is a stress (the contact
# cohesion) keeps its parameters at every level, so what changes from row to row is only the
# resolution.
#
#   bench/sim/resolution.sh BUILD_DIR [OUT_DIR]
#   FACTORS="1 0.7 0.5" SEEDS="1 2" MIRRORS="0 1" DEPTH=220 COHESION=125500 WIDE=260 bench/sim/resolution.sh build/release
#
# FACTORS: the band's radius factors (1: no band, today's bed; empty: none, for WIDE alone); SEEDS: one bed each; MIRRORS: 0
# for the bed as it settled, 1 for the same bed mirrored along travel (the tool meets the soil in
# the other order: a second replica that costs a pass and no bed, as `furrow calibrate`'s odd
# replicas do); "0 1" gives two replicas a seed. DEPTH in
# mm; COHESION: the contact cohesion in Pa (default: the demo's calibrated soil); BAND_HALF,
# TRANSITION: the band's half width and transition in m; WIDE: a depth to run also in the bin
# twice as wide (none if empty). Beds are cached ($FURROW_BED_CACHE): a second run costs the
# passes only.
set -euo pipefail
build=${1:?build dir}; out=${2:-/tmp/furrow-resolution}
furrow="$build/app/furrow"
here=$(cd "$(dirname "$0")/../.." && pwd)
factors=${FACTORS-"1 0.7 0.5"}; seeds=${SEEDS:-"1 2"}; depth=${DEPTH:-220}
cohesion=${COHESION:-125500}; half=${BAND_HALF:-0.06}; transition=${TRANSITION:-0.05}; wide=${WIDE:-}
mirrors=${MIRRORS:-0}
mkdir -p "$out"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(cut -d' ' -f1-3 /proc/loadavg)"

# preset NAME FACTOR SEED WIDTH_SCALE MIRROR: the quick preset's cohesive soil with the band,
# seed and mirror.
preset() {
  python3 - "$here/simlink/presets/quick.json" "$out/$1.json" "$2" "$3" "$4" "$cohesion" "$half" "$transition" "${5:-0}" <<'PY'
import json, sys
src, dst, f, seed, widen, coh, half, trans, mirror = sys.argv[1:10]
p = json.load(open(src))
b = p["bed"]
p["name"] = dst.rsplit("/", 1)[-1][:-5]
p["description"] = "resolution study: quick's bin, contact cohesion %s Pa, band x%s, seed %s" % (coh, f, seed)
p["bonds"] = "none"
p["rest_before_bonding_s"] = 0.03
p["stop_rule"] = {"relative_sem": 0.02, "min_travel_m": 0.3}
b["soil_contact"]["cohesion_pa"] = float(coh)
b["soil_contact"]["cohesion_radius_multiplier"] = 1.0
b["seed"] = int(seed)
if mirror == "1":
    p["mirror_bed_along_travel"] = True
    p["description"] += ", mirrored along travel"
if float(widen) != 1:
    b["bin_size_m"][1] *= float(widen)
    b["count"] = int(round(b["count"] * float(widen)))
if float(f) < 1:
    b["band"] = {"radius_factor": float(f), "half_width_m": float(half), "transition_m": float(trans),
                 "transition_levels": 1}
json.dump(p, open(dst, "w"), indent=1)
PY
}

# run NAME DEPTH: one pass, its summary JSON beside the result.
run() {
  "$furrow" sim --preset "$out/$1.json" --depth-mm "$2" --threads 0 --no-progress --json \
    --out "$out/$1-$2.h5" > "$out/$1-$2.json"
}

table() {
  python3 - "$out" "$depth" "$@" <<'PY'
import json, math, sys
out, depth, label, rows = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4:]
print("| " + label + " | spheres | band mean diameter / mm | point / mean diameter | replicas | steady draft / N | "
      "standard error / N | levels off | pass wall time / s |")
print("|---|---|---|---|---|---|---|---|---|")
last = []
for row in rows:
    f, names = row.split("=")
    s = [json.load(open("%s/%s-%d.json" % (out, n, depth))) for n in names.split(",")]
    m = [x["steady_mean_n"] for x in s]
    mean = sum(m) / len(m)
    se = (math.sqrt(sum((v - mean) ** 2 for v in m) / (len(m) - 1)) / math.sqrt(len(m))) if len(m) > 1 else float("nan")
    b = s[0]["bed"]
    d = b.get("band_mean_diameter_m") or (b["radius_min_m"] + b["radius_max_m"])
    wall = [x["wall_time_s"] - (0 if x["bed"]["from_cache"] else x["bed"]["build_wall_time_s"]) for x in s]
    print("| %s | %d | %.1f | %.2f | %d | %.0f | %s | %d of %d | %.0f |" % (
        f, b["spheres"], 1e3 * d, 0.06 / d, len(m), mean, "n/a" if math.isnan(se) else "%.0f" % se,
        sum(1 for x in s if x["levels_off"]), len(m), sum(wall) / len(wall)))
    last.append((f, mean, se))
# The issue's test of convergence: the two finest levels differ by less than their replicas'
# combined standard error, sqrt(se_a^2 + se_b^2).
if len(last) >= 2:
    (fa, ma, sa), (fb, mb, sb) = last[-2], last[-1]
    if math.isnan(sa) or math.isnan(sb):
        print("\n%s and %s differ by %.0f N (%.1f %%); no standard error without two replicas each" % (fa, fb, mb - ma, 100 * (mb - ma) / ma))
    else:
        comb = math.hypot(sa, sb)
        print("\n%s and %s differ by %.0f N (%.1f %%), combined standard error %.0f N: %s" % (
            fa, fb, mb - ma, 100 * (mb - ma) / ma, comb, "converged" if abs(mb - ma) < comb else "not converged"))
PY
}

mtag() { [ "$1" = 1 ] && echo "-m" || true; }

# Seeds outer, then mirrors, factors inner: a study cut short still has one replica of every level. Passes
# already made (their JSON present) are not run again; TABLE_ONLY=1 prints the table of what is there.
if [ -z "${TABLE_ONLY:-}" ]; then
  for s in $seeds; do
    for m in $mirrors; do
      for f in $factors; do
        n="res-f$f-s$s$(mtag "$m")"
        [ -s "$out/$n-$depth.json" ] || { preset "$n" "$f" "$s" 1 "$m" && run "$n" "$depth"; }
      done
      if [ -n "$wide" ]; then
        for w in narrow wide; do
          n="res-$w-s$s$(mtag "$m")"
          [ -s "$out/$n-$wide.json" ] || { preset "$n" 1 "$s" "$([ $w = wide ] && echo 2 || echo 1)" "$m" && run "$n" "$wide"; }
        done
      fi
    done
  done
fi

# NAME-PREFIX: "label=name,name" for the replicas whose result is there.
present() {
  local label=$1 prefix=$2 d=$3 names=()
  for s in $seeds; do
    for m in $mirrors; do
      local n="$prefix-s$s$(mtag "$m")"
      [ -s "$out/$n-$d.json" ] && names+=("$n")
    done
  done
  [ ${#names[@]} -gt 0 ] && echo "$label=$(IFS=,; echo "${names[*]}")"
}
rows=()
for f in $factors; do r=$(present "$f" "res-f$f" "$depth") && rows+=("$r"); done
if [ ${#rows[@]} -gt 0 ]; then
  echo
  echo "depth $depth mm, contact cohesion $cohesion Pa, band half width $half m, transition $transition m"
  table "band factor" "${rows[@]}"
fi
if [ -n "$wide" ]; then
  echo
  echo "depth $wide mm: the bin as it is (0.3 m) and twice as wide (0.6 m), no band"
  rows=()
  for w in narrow wide; do r=$(present "$w" "res-$w" "$wide") && rows+=("$r"); done
  depth=$wide table "bin" "${rows[@]}"
fi
