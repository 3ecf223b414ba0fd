#!/usr/bin/env bash
# The main job (README): installs what is missing, builds, starts the furrow daemon on a fresh
# database, logs the study's six field runs through it (220, 180 and 260 mm, two repeats each,
# streamed by the collector simulator over TCP with radio faults). Once two depths have runs the
# daemon calibrates the cohesive soil on the `quick-long` preset at 220 mm (one fitted number, the
# contact cohesion: docs/calibration.md), then simulates every depth with it (two replicas each);
# the script shows the jobs' progress and ends with the summary table (training and held-out
# errors) and the report's address. The daemon keeps serving; the script says how to stop it.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${JOBS:-$(nproc)}"
PORT="${PORT:-8080}"          # the report
SRC_PORT="${SRC_PORT:-47001}" # where the daemon listens for the collector link
RUN_S="${RUN_S:-16}"          # seconds per field run (streamed in real time)
bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$JOBS" --target furrow
F="$PWD/build/release/app/furrow"
URL="http://127.0.0.1:$PORT"
out=demo
if [ -f "$out/serve.pid" ] && kill -0 "$(cat "$out/serve.pid")" 2>/dev/null; then
  echo "stopping the previous demo daemon (pid $(cat "$out/serve.pid"))"
  kill "$(cat "$out/serve.pid")" && sleep 1
fi
rm -rf "$out" && mkdir -p "$out"
db="$out/furrow.db"

cat > "$out/serve.json" <<JSON
{"result_dir": "$out/results",
 "soil_calibration": {"mode": "auto", "calibrate_at_depth_mm": 220, "replicas": 1, "sim_replicas": 2, "soil_test_spheres": 1000}}
JSON
"$F" serve --config "$out/serve.json" --db "$db" --journal-dir "$out/journal" --port "$PORT" \
  --source "tcp-listen://127.0.0.1:$SRC_PORT" > "$out/serve.log" 2>&1 &
echo $! > "$out/serve.pid"
for _ in $(seq 100); do
  grep -q "listening on" "$out/serve.log" 2>/dev/null && break
  kill -0 "$(cat "$out/serve.pid")" 2>/dev/null || { cat "$out/serve.log"; echo "demo: the daemon did not start" >&2; exit 1; }
  sleep 0.1
done
grep -q "listening on" "$out/serve.log" || { cat "$out/serve.log"; echo "demo: the daemon did not start" >&2; exit 1; }
echo "daemon up at $URL (pid $(cat "$out/serve.pid"), log $out/serve.log); live view: $URL/report/live"

seed=1
# The training depth first: both its repeats are in before the calibration is queued (when a
# second depth has a run), so its target is their mean.
for depth in 220 180 260; do
  for repeat in 1 2; do
    id=$("$F" run --url "$URL" start --depth-mm "$depth" --speed-mps 1 --repeat "$repeat" --tare-s 2 \
      --moisture-pct 19 --porosity 0.40 --texture "wheat stubble")
    echo "run $id: ${depth} mm, repeat $repeat: streaming ${RUN_S} s from the collector simulator..."
    "$F" collector-sim --depth-mm "$depth" --duration-s "$RUN_S" --seed "$seed" --realtime \
      --noise-bursts 10 --crc-errors 4 --drop 3 --duplicate 2 | socat -u - "TCP:127.0.0.1:$SRC_PORT"
    sleep 0.7  # the last samples reach the store (commit interval 500 ms)
    "$F" run --url "$URL" stop --json > "$out/run-$id.json"
    seed=$((seed + 1))
  done
done
echo
"$F" runs --db "$db"
echo
echo "the daemon's worker calibrates the soil at 220 mm, then simulates every depth with it (the first job builds the soil bed),"
echo "then tests the calibrated soil in the virtual triaxial cell (its c and phi feed the tine-theory column):"
while :; do
  line=$("$F" jobs --db "$db" --json | python3 -c '
import json, sys
jobs = json.load(sys.stdin)
left = [j for j in jobs if j["state"] in ("queued", "running")]
def what(p):
    kind = p.get("kind", "pass")
    if kind == "soiltest":
        return "triaxial"
    return ("calibrate@" if kind == "calibration" else "") + "%.0fmm" % p["depth_setpoint_mm"]
print(len(left), " ".join("%s:%s:%s:%.0f%%" % (j["id"], what(j["params"]), j["state"], 100 * j["progress"]) for j in jobs))')
  echo "  $(date +%H:%M:%S) ${line#* }"
  [ "${line%% *}" = 0 ] && break
  kill -0 "$(cat "$out/serve.pid")" 2>/dev/null || { tail "$out/serve.log"; echo "demo: the daemon stopped" >&2; exit 1; }
  sleep 10
done
echo
"$F" jobs --db "$db"
echo
"$F" soils --db "$db"
echo
python3 - "$URL/api/summary?format=csv" <<'PY' || true
import csv, io, sys, urllib.request
rows = list(csv.reader(io.StringIO(urllib.request.urlopen(sys.argv[1], timeout=10).read().decode())))
# The columns a reader of the study wants first (the CSV has more: the ASABE band, ranges, ...).
keep = ["depth_mm", "field_runs", "field_mean_n", "field_stddev_n", "sim_mean_n", "sim_spread_n", "sim_replicas",
        "signed_error_pct", "role", "sim_levels_off", "tine_draft_n"]
idx = [rows[0].index(k) for k in keep if k in rows[0]]
rows = [[r[i] for i in idx] for r in rows]
w = [max(len(r[i]) for r in rows if i < len(r)) for i in range(len(rows[0]))]
for r in rows:
    print("  ".join(c.ljust(w[i]) for i, c in enumerate(r)))
PY
python3 - "$URL/api/summary" <<'PY' || true
import json, sys, urllib.request
s = json.load(urllib.request.urlopen(sys.argv[1], timeout=10))
t = s.get("tine_theory")
if t:
    print("the DEM soil in the triaxial cell (%s): c = %.1f kPa, phi = %.1f deg; tine_draft_n: Godwin & Spoor with them"
          % (t["soil"], t["cohesion_kpa"], t["friction_angle_deg"]))
    if t.get("residual_cohesion_kpa") is not None:
        print("  once failed (the residual envelope): c = %.1f kPa, phi = %.1f deg"
              % (t["residual_cohesion_kpa"], t["residual_friction_angle_deg"]))
trend = s.get("depth_trend") or {}
def n_of(e):
    if e.get("exponent") is None:
        return "no fit (%d depth)" % e.get("depths", 0)
    se = e.get("exponent_se")
    return "n = %.2f%s over %d depths" % (e["exponent"], "" if se is None else " +/- %.2f" % se, e["depths"])
if trend.get("field"):
    print("depth trend, draft ~ d^n: field " + n_of(trend["field"]))
    for e in trend.get("simulations", []):
        extra = (" tool " + e["tool"] if e.get("tool") else "") + (" " + json.dumps(e["overrides"]) if e.get("overrides") else "")
        print("  simulated, %s %s%s: %s" % ("soil model" if e.get("calibrated") else "preset", e["soil"], extra, n_of(e)))
PY
"$F" report --db "$db" --out "$out/report.html" >/dev/null && echo "self-contained report: $out/report.html"
echo
echo "the soil was fitted at 220 mm only (training); 180 and 260 mm are predictions (held out): docs/calibration.md."
echo "report: $URL/"
echo "(the daemon keeps serving; stop it with: kill $(cat "$out/serve.pid"))"
