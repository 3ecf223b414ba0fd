#!/usr/bin/env bash
# The active window against its size: one pass with the window off and one per (reach, ahead)
# pair, each on one thread, with the steady draft, its standard error, the share held and the
# CPU time (docs/subsoiler.md, "The active window").
#
#   bench/sim/window_pass.sh [BUILD_DIR] [DEPTH_MM]
#   env: PRESET=bench/sim/presets/quick-cemented.json  SIZES="0.12:0 0.12:0.2 0.2:0"  (reach:ahead, m)
#        JOBS=2 (passes at once: one per core; user CPU time is what to compare on a shared machine)
#        WORK=/tmp/furrow_window_pass
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
BUILD=${1:-build/release}
DEPTH=${2:-220}
PRESET=${PRESET:-$HERE/presets/quick-cemented.json}
SIZES=${SIZES:-0.12:0 0.12:0.2 0.2:0}
JOBS=${JOBS:-2}
WORK=${WORK:-/tmp/furrow_window_pass}
FURROW=$BUILD/app/furrow
[ -x "$FURROW" ] || { echo "$FURROW not built" >&2; exit 1; }
mkdir -p "$WORK"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "preset $PRESET, $DEPTH mm, 1 m/s, one thread per pass, $JOBS at once"
run() {  # name, extra arguments
  local name=$1; shift
  /usr/bin/time -f "%e %U" -o "$WORK/$name.time" "$FURROW" sim --depth-mm "$DEPTH" --preset "$PRESET" --threads 1 \
    --json --no-progress --out "$WORK/$name.h5" "$@" > "$WORK/$name.json"
}
names=(off)
run off --window off &
for s in $SIZES; do
  while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do sleep 1; done
  r=${s%%:*} a=${s##*:}
  names+=("r${r}_a${a}")
  run "r${r}_a${a}" --window on --window-reach-m "$r" --window-ahead-m "$a" &
done
wait
printf '%-14s %10s %8s %6s %8s %8s\n' window draft_N sem_N held cpu_s wall_s
for n in "${names[@]}"; do
  read -r wall cpu < "$WORK/$n.time"
  python3 - "$WORK/$n.json" "$n" "$cpu" "$wall" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print("%-14s %10.1f %8.1f %6.3f %8s %8s" % (sys.argv[2], s["steady_mean_n"], s["steady_sem_n"], s.get("window_held_share", 0),
                                            sys.argv[3], sys.argv[4]))
PY
done
