#!/usr/bin/env bash
# The resolution study (docs/subsoiler.md, "Resolution study"): the draft of one cohesive soil at
# one depth on beds whose band along the tool's path is finer by each factor, replicas on
# independent beds (seeds) and their mirrors, the steady means and the mean over one stretch of
# the bin, with their standard errors; then, optionally, one depth in bins twice as wide and
# twice as long. A soil whose strength is a stress (the contact cohesion) keeps its parameters
# at every level, so what changes from row to row is only the resolution (or the bin).
#
#   bench/sim/resolution.sh BUILD_DIR [OUT_DIR]
#   FACTORS="1 0.7 0.5" SEEDS="1 2" MIRRORS="0 1" DEPTH=220 WIDE=260 BINS="narrow wide long" \
#     bench/sim/resolution.sh build/release
#
# FACTORS   the band's radius factors (1: no band, today's bed; empty: no band rows)
# SEEDS     one bed each
# MIRRORS   0: the bed as it settled; 1: the same bed mirrored along travel (the tool meets the
#           soil in the other order: a replica that costs a pass and no bed, as `furrow
#           calibrate`'s odd replicas); "0 1": two replicas a seed
# DEPTH     mm (220)
# COHESION  the contact cohesion, Pa (the demo's calibrated soil, 125500)
# BAND_HALF, TRANSITION   the band's half width and transition, m (0.06, 0.05)
# WINDOW    the stretch of travel whose mean draft every pass is compared on, from and to, m
#           ("0.1 0.3": every pass travels it, since the stopping rule's least travel is 0.3 m)
# WIDE      a depth to run in other bins, no band (none if empty); BINS which ("narrow wide"):
#           narrow is quick's 0.9 x 0.3 m, wide twice as wide, long twice as long
# TRAVEL    the tool's travel, m (the preset's, 0.7: quick's 0.9 m bin); STOP "off" runs every
#           pass its whole travel (the stopping rule on by default). Give another OUT_DIR when
#           changing either: a pass whose JSON is there is not run again.
# SNAPSHOT_S  a snapshot of the spheres every so many seconds (none by default), for
#           bench/sim/soil_motion.py
# Beds are cached ($FURROW_BED_CACHE): a second run costs the passes only; passes already made
# (their JSON present) are not run again; TABLE_ONLY=1 prints the tables of what is there.
set -euo pipefail
build=${1:?build dir}; out=${2:-/tmp/furrow-resolution}
furrow="$build/app/furrow"
here=$(cd "$(dirname "$0")/../.." && pwd)
factors=${FACTORS-"1 0.7 0.5"}; seeds=${SEEDS:-"1 2"}; depth=${DEPTH:-220}
cohesion=${COHESION:-125500}; half=${BAND_HALF:-0.06}; transition=${TRANSITION:-0.05}; wide=${WIDE:-}
mirrors=${MIRRORS:-0}; window=${WINDOW:-"0.1 0.3"}; bins=${BINS:-"narrow wide"}
travel=${TRAVEL:-}; stop=${STOP:-on}; snapshot_s=${SNAPSHOT_S:-}
case $stop in on|off) ;; *) echo "STOP: on or off, not '$stop'" >&2; exit 2 ;; esac
mkdir -p "$out"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(cut -d' ' -f1-3 /proc/loadavg)"

# preset NAME FACTOR SEED WIDTH_SCALE MIRROR LENGTH_SCALE: the quick preset's cohesive soil with
# the band, seed, mirror and bin.
preset() {
  python3 - "$here/simlink/presets/quick.json" "$out/$1.json" "$2" "$3" "$4" "$cohesion" "$half" "$transition" "${5:-0}" "${6:-1}" "$travel" "$stop" "$snapshot_s" <<'PY'
import json, sys
src, dst, f, seed, widen, coh, half, trans, mirror, lengthen, travel, stop, snap = sys.argv[1:14]
p = json.load(open(src))
b = p["bed"]
p["name"] = dst.rsplit("/", 1)[-1][:-5]
p["description"] = "resolution study: quick's bin, contact cohesion %s Pa, band x%s, seed %s" % (coh, f, seed)
p["bonds"] = "none"
p["rest_before_bonding_s"] = 0.03
p["stop_rule"] = {"relative_sem": 0.02, "min_travel_m": 0.3} if stop == "on" else {"enabled": False}
if travel:
    p["travel_m"] = float(travel)
if snap:
    p["snapshot_interval_s"] = float(snap)
b["soil_contact"]["cohesion_pa"] = float(coh)
b["soil_contact"]["cohesion_radius_multiplier"] = 1.0
b["seed"] = int(seed)
if mirror == "1":
    p["mirror_bed_along_travel"] = True
    p["description"] += ", mirrored along travel"
if float(widen) != 1:
    b["bin_size_m"][1] *= float(widen)
    b["count"] = int(round(b["count"] * float(widen)))
if float(lengthen) != 1:  # the travel stays: the far wall is farther ahead
    b["bin_size_m"][0] *= float(lengthen)
    b["count"] = int(round(b["count"] * float(lengthen)))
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
  python3 - "$furrow" "$out" "$depth" "$window" "$@" <<'PY'
import csv, json, math, subprocess, sys, tempfile
furrow, out, depth, window, label, rows = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6:]
w0, w1 = (float(v) for v in window.split())

def window_mean(h5):
    # The curve as furrow's own reader gives it (`furrow sim-plot --csv`).
    with tempfile.TemporaryDirectory() as t:
        subprocess.run([furrow, "sim-plot", h5, "--out", t + "/c.svg", "--csv", t + "/c.csv"],
                       stdout=subprocess.DEVNULL, check=True)
        rows = list(csv.DictReader(open(t + "/c.csv")))
    x = [float(r["tool_x_m"]) for r in rows]
    got = [float(r["draft_n"]) for r, xi in zip(rows, x) if w0 <= xi - x[0] < w1]
    return sum(got) / len(got) if got else float("nan"), (x[-1] - x[0] if x else 0.0)

def mean_se(v):
    m = sum(v) / len(v)
    return m, (math.sqrt(sum((a - m) ** 2 for a in v) / (len(v) - 1) / len(v)) if len(v) > 1 else float("nan"))

def show(m, se):
    return "%.0f" % m + ("" if math.isnan(se) else " +/- %.0f" % se)

print("| " + label + " | spheres | band mean diameter / mm | point / mean diameter | replicas | steady draft / N | "
      "levels off | travel / m | draft over travel %.2f-%.2f m / N | pass wall time / s |" % (w0, w1))
print("|---|---|---|---|---|---|---|---|---|---|")
last = []
for row in rows:
    f, names = row.split("=")
    s = [json.load(open("%s/%s-%d.json" % (out, n, depth))) for n in names.split(",")]
    win = [window_mean("%s/%s-%d.h5" % (out, n, depth)) for n in names.split(",")]
    m, se = mean_se([x["steady_mean_n"] for x in s])
    wm, wse = mean_se([w[0] for w in win])
    b = s[0]["bed"]
    d = b.get("band_mean_diameter_m") or (b["radius_min_m"] + b["radius_max_m"])
    wall = [x["wall_time_s"] - (0 if x["bed"]["from_cache"] else x["bed"]["build_wall_time_s"]) for x in s]
    print("| %s | %d | %.1f | %.2f | %d | %s | %d of %d | %s | %s | %.0f |" % (
        f, b["spheres"], 1e3 * d, 0.06 / d, len(s), show(m, se), sum(1 for x in s if x["levels_off"]), len(s),
        ", ".join("%.2f" % w[1] for w in win), show(wm, wse), sum(wall) / len(wall)))
    last.append((f, (m, se), (wm, wse)))
# The issue's test of convergence: the two finest levels differ by less than their replicas'
# combined standard error, sqrt(se_a^2 + se_b^2); a bin is compared with quick's (the first row)
# the same way. Shown for the steady means (each pass ends where its stopping rule does, and a
# draft that still rises makes its mean depend on where) and for the same stretch of the bin in
# every pass (WINDOW, in m of travel).
pairs = [(last[0], r) for r in last[1:]] if label == "bin" else ([(last[-2], last[-1])] if len(last) >= 2 else [])
for (fa, sa, wa), (fb, sb, wb) in pairs:
    for what, (ma, ea), (mb, eb) in (("steady draft", sa, sb), ("draft over travel %.2f-%.2f m" % (w0, w1), wa, wb)):
        line = "%s: %s and %s differ by %.0f N (%.1f %%)" % (what, fa, fb, mb - ma, 100 * (mb - ma) / ma)
        if math.isnan(ea) or math.isnan(eb):
            print(line + "; no standard error without two replicas each")
        else:
            comb = math.hypot(ea, eb)
            verdict = ("the same" if label == "bin" else "converged") if abs(mb - ma) < comb else \
                      ("different" if label == "bin" else "not converged")
            print(line + ", combined standard error %.0f N: %s" % (comb, verdict))
PY
}

mtag() { [ "$1" = 1 ] && echo "-m" || true; }

# Seeds outer, then mirrors, factors inner: a study cut short still has one replica of every level.
if [ -z "${TABLE_ONLY:-}" ]; then
  for s in $seeds; do
    for m in $mirrors; do
      for f in $factors; do
        n="res-f$f-s$s$(mtag "$m")"
        [ -s "$out/$n-$depth.json" ] || { preset "$n" "$f" "$s" 1 "$m" && run "$n" "$depth"; }
      done
      if [ -n "$wide" ]; then
        for w in $bins; do
          n="res-$w-s$s$(mtag "$m")"
          case $w in narrow) ws=1 ls=1 ;; wide) ws=2 ls=1 ;; long) ws=1 ls=2 ;; *) echo "BINS: unknown bin $w" >&2; exit 2 ;; esac
          [ -s "$out/$n-$wide.json" ] || { preset "$n" 1 "$s" "$ws" "$m" "$ls" && run "$n" "$wide"; }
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
  echo "depth $wide mm, no band: quick's bin (narrow, 0.9 x 0.3 m), twice as wide (0.9 x 0.6 m), twice as long (1.8 x 0.3 m)"
  rows=()
  for w in $bins; do r=$(present "$w" "res-$w" "$wide") && rows+=("$r"); done
  depth=$wide table "bin" "${rows[@]}"
fi
