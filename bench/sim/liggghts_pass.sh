#!/usr/bin/env bash
# The LIGGGHTS yardstick: the same unbonded quick pass in furrow and in LIGGGHTS 3.8, back to
# back, with both draft curves' steady means (one rule: analysis::mser5) and both wall times.
#
#   bench/sim/liggghts_pass.sh [BUILD_DIR] [DEPTH_MM]
#   env: THREADS="2" (furrow thread counts) RANKS="1 2" (LIGGGHTS rank counts) SPEED=1
#        WINDOWS="off on" (furrow with its active window off and on; on: the preset's window (quick-unbonded: reach 0.1 m, 0.2 m ahead), or
#        WINDOW_ARGS="--window-reach-m R --window-ahead-m A")
#        FURROW_ARGS="--resting on" (more arguments for furrow sim)
#        WORK=/tmp/furrow_liggghts_pass PRESET=bench/sim/presets/quick-unbonded.json
#
# 1. exports the pass (bed, tool at its start, time step, contacts) for LIGGGHTS;
# 2. runs `furrow sim` on the unbonded preset on each of THREADS threads, window off and on;
# 3. runs LIGGGHTS (bench/sim/in.liggghts_pass) on each of RANKS MPI ranks;
# 4. prints both steady means, their difference relative to furrow's, the wall (and CPU) times
#    and the ratio LIGGGHTS time / furrow time. bench/sim/LIGGGHTS.md says what matches.
# Needs: the targets furrow and furrow_liggghts_scene built in BUILD_DIR; liggghts and mpirun
# (apt-get install -y liggghts). The runs are niced (nice -n 5): the machine may be shared, and
# then the wall times say more about the neighbours than about the engines (see the load line).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
BUILD=${1:-build/release}
DEPTH=${2:-220}
SPEED=${SPEED:-1}
THREADS=${THREADS:-2}
RANKS=${RANKS:-1 2}
PRESET=${PRESET:-$HERE/presets/quick-unbonded.json}
WORK=${WORK:-/tmp/furrow_liggghts_pass}
FURROW_ARGS=${FURROW_ARGS:-}
WINDOWS=${WINDOWS:-off on}
WINDOW_ARGS=${WINDOW_ARGS:-}
FURROW=$BUILD/app/furrow
SCENE=$BUILD/bench/sim/furrow_liggghts_scene
command -v liggghts >/dev/null || { echo "liggghts not found (apt-get install -y liggghts)" >&2; exit 1; }
command -v mpirun >/dev/null || { echo "mpirun not found (apt-get install -y liggghts brings it)" >&2; exit 1; }
for b in "$FURROW" "$SCENE"; do [ -x "$b" ] || { echo "$b not built" >&2; exit 1; }; done
mkdir -p "$WORK"
kv() { sed -n "s/.* $1=\([^ ]*\).*/\1/p"; }  # the value of key=value in a STEADY/EXPORT line
# timed FILE cmd...: runs cmd (its output untouched), writes "wall_s cpu_s" (cpu = user + sys of
# the process and its children: for MPI, all ranks) to FILE.
timed() {
  local f=$1; shift
  local TIMEFORMAT='%R %U %S'
  { time "$@" 2>&3; } 3>&2 2> "$f.t"
  awk '{printf "%.1f %.1f\n", $1, $2 + $3}' "$f.t" > "$f"
  rm -f "$f.t"
}
load() { cut -d' ' -f1-3 /proc/loadavg; }

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), load $(load)"
SC=$WORK/scene_${DEPTH}
echo "== export ($PRESET, $DEPTH mm, $SPEED m/s) -> $SC"
"$SCENE" export --preset "$PRESET" --depth-mm "$DEPTH" --speed-mps "$SPEED" --out "$SC" --threads 2 | tee "$WORK/export_$DEPTH.txt"
DT=$(kv dt < "$WORK/export_$DEPTH.txt")

declare -A FUR_MEAN FUR_WALL FUR_CPU FUR_PASS FUR_LOAD LIG_MEAN LIG_WALL LIG_CPU LIG_LOOP LIG_LOAD
for T0 in $THREADS; do for W in $WINDOWS; do
  T=$T0-$W
  WARGS="--window $W"; [ "$W" = on ] && WARGS="$WARGS $WINDOW_ARGS"
  echo "== furrow sim, $T0 thread(s), window $W, load $(load)"
  FUR_LOAD[$T]=$(load)
  R=$WORK/furrow_${DEPTH}_t$T
  timed "$R.time" nice -n 5 "$FURROW" sim --depth-mm "$DEPTH" --speed-mps "$SPEED" --preset "$PRESET" --threads "$T0" \
    --json --no-progress --out "$R.h5" $WARGS $FURROW_ARGS > "$R.json"
  read -r FUR_WALL[$T] FUR_CPU[$T] < "$R.time"
  ST=$("$SCENE" steady --result "$R.h5" --write-csv "$R.csv")
  echo "furrow:   $ST"
  python3 - "$R.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print("furrow sim: steady_mean_n=%.1f wall_time_s=%.1f neighbour_rebuilds=%d bonds %d, broken %d (%d before the tool "
      "reached the soil), bed %d spheres from cache: %s" % (s["steady_mean_n"], s["wall_time_s"], s["neighbour_rebuilds"],
      s["bonds_total"], s["bonds_broken"], s["bonds_broken_before_tool"], s["bed"]["spheres"], s["bed"]["from_cache"]))
print("furrow sim: steady_sem_n=%.1f window_held_share=%.3f" % (s["steady_sem_n"], s.get("window_held_share", 0)))
PY
  FUR_DT=$(echo "$ST" | kv time_step_s)
  awk -v a="$DT" -v b="$FUR_DT" 'BEGIN {if (a + 0 != b + 0) {print "time step differs: export " a ", furrow " b > "/dev/stderr"; exit 1}}'
  FUR_MEAN[$T]=$(echo "$ST" | kv mean_n)
  FUR_PASS[$T]=$(python3 -c 'import json,sys; print("%.1f" % json.load(open(sys.argv[1]))["wall_time_s"])' "$R.json")
done; done

for NP in $RANKS; do
  # Cut across y (the tool runs along x through the middle; a cut along x leaves a rank with
  # the empty approach at x < 0).
  if [ "$NP" -ge 2 ]; then PX=1; PY=$NP; else PX=1; PY=1; fi
  LOG=$WORK/liggghts_${DEPTH}_np$NP.log
  FORCE=$WORK/liggghts_${DEPTH}_np$NP.force
  echo "== LIGGGHTS, $NP rank(s) (grid $PX x $PY x 1), load $(load)"
  LIG_LOAD[$NP]=$(load)
  # -screen to a file, not none: LIGGGHTS 3.8's STL reader writes to the screen unchecked.
  timed "$LOG.time" nice -n 5 mpirun --allow-run-as-root --oversubscribe -np "$NP" liggghts -in "$HERE/in.liggghts_pass" \
    -var dir "$SC" -var out "$FORCE" -var px "$PX" -var py "$PY" -echo none -screen "$LOG.screen" -log "$LOG"
  read -r LIG_WALL[$NP] LIG_CPU[$NP] < "$LOG.time"
  LIG_LOOP[$NP]=$(awk '/^Loop time of/ {printf "%.1f", $4}' "$LOG" | tail -1)
  # fix ave/time rows: step fx fy fz (force of the soil on the tool). Draft = -fx, as furrow
  # records it; furrow's curve starts with t = 0 (no force yet), so does this one.
  CSV=$WORK/liggghts_${DEPTH}_np$NP.csv
  awk -v dt="$DT" 'BEGIN {print "time_s,draft_n"} /^#/ {next} NF >= 2 {
      if (!started && $1 != 0) print "0,0"; started = 1; printf "%.10g,%.10g\n", $1 * dt, -$2}' "$FORCE" > "$CSV"
  ST=$("$SCENE" steady --csv "$CSV")
  echo "LIGGGHTS: $ST"
  LIG_MEAN[$NP]=$(echo "$ST" | kv mean_n)
done

echo "== summary ($DEPTH mm, $SPEED m/s, unbonded quick bed; wall times on a possibly shared machine: see the loads)"
for T0 in $THREADS; do for W in $WINDOWS; do T=$T0-$W
  printf 'furrow   %s (threads-window): steady mean %7.1f N   wall %6.1f s (pass %s s), cpu %6.1f s, load before %s\n' \
    "$T" "${FUR_MEAN[$T]}" "${FUR_WALL[$T]}" "${FUR_PASS[$T]}" "${FUR_CPU[$T]}" "${FUR_LOAD[$T]}"
done; done
for NP in $RANKS; do
  printf 'LIGGGHTS %d rank(s):   steady mean %7.1f N   wall %6.1f s (loop %s s), cpu %6.1f s, load before %s\n' \
    "$NP" "${LIG_MEAN[$NP]}" "${LIG_WALL[$NP]}" "${LIG_LOOP[$NP]}" "${LIG_CPU[$NP]}" "${LIG_LOAD[$NP]}"
done
for NP in $RANKS; do
  for T0 in $THREADS; do for W in $WINDOWS; do T=$T0-$W
    awk -v f="${FUR_MEAN[$T]}" -v l="${LIG_MEAN[$NP]}" -v fw="${FUR_WALL[$T]}" -v lw="${LIG_WALL[$NP]}" \
        -v fc="${FUR_CPU[$T]}" -v lc="${LIG_CPU[$NP]}" -v np="$NP" -v t="$T" \
      'BEGIN {printf "LIGGGHTS %d rank(s) vs furrow %s (threads-window): draft %+.1f %% of furrow'"'"'s; time LIGGGHTS/furrow = %.2f (wall), %.2f (cpu)\n",
              np, t, 100 * (l - f) / f, lw / fw, lc / fc}'
  done; done
done
