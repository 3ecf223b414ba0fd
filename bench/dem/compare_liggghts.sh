#!/usr/bin/env bash
# furrow vs LIGGGHTS 3.8 on the same settled bed, back to back.
#
#   bench/dem/compare_liggghts.sh [BUILD_DIR] [N] [STEPS]
#
# 1. settles N spheres (radii uniform 6-18 mm, 2760 kg/m^3, kn 4e5, ks 3.5e5 N/m, friction 0.93,
#    damping ratios 0.8 / 0.6) dropped into a 1 x 0.5 m bin with dt = 1e-5 s, once, and keeps the
#    bed in $WORK (reused on later runs; SETTLE steps, default 110000 = 1.1 s);
# 2. times furrow on that bed for STEPS steps on 1 and 2 threads, unbonded and bonded;
# 3. times LIGGGHTS (pair_style gran model hooke/stiffness tangential history, the same walls and
#    time step) on the same bed on 1 and 2 MPI ranks;
# 4. prints both rates and their ratio.
# Needs: apt-get install -y liggghts (brings mpirun).
set -euo pipefail
BUILD=${1:-build/release}
N=${2:-40000}
STEPS=${3:-2000}
SETTLE=${SETTLE:-110000}
WORK=${WORK:-/tmp/furrow_dem_compare}
HERE=$(cd "$(dirname "$0")" && pwd)
BENCH=$BUILD/bench/dem/furrow_dem_bench
mkdir -p "$WORK"
command -v liggghts >/dev/null || { echo "liggghts not found (apt-get install -y liggghts)" >&2; exit 1; }

BED=$WORK/bed_$N.h5
if [ ! -f "$BED" ]; then
  echo "== settling $N spheres ($SETTLE steps), once"
  "$BENCH" --n "$N" --settle-steps "$SETTLE" --steps 0 --threads 2 --save-bed "$BED" | tail -3
fi

echo "== furrow: $STEPS steps on the settled bed"
"$BENCH" --load-bed "$BED" --settle-steps 0 --steps "$STEPS" --threads 1,2 --bonded \
  --liggghts-data "$WORK/bed_$N.data" | tee "$WORK/furrow_$N.txt"
LX=$(sed -n 's/^BIN lx=\([^ ]*\) .*/\1/p' "$WORK/furrow_$N.txt")
LY=$(sed -n 's/^BIN .*ly=\([^ ]*\) .*/\1/p' "$WORK/furrow_$N.txt")
SKIN=$(sed -n 's/^BIN .*skin=\([^ ]*\).*/\1/p' "$WORK/furrow_$N.txt")
# LIGGGHTS multiplies gamma by the pair's effective mass (absolute_damping off); these match the
# damping ratios 0.8 / 0.6 for the mean sphere (r = 12 mm, m_eff = 0.01 kg): 2 beta sqrt(k/m_eff).
GN=10119
GT=7100

best_lig=0
for NP in 1 2; do
  LOG=$WORK/liggghts_${N}_np$NP.log
  mpirun --allow-run-as-root --oversubscribe -np "$NP" liggghts -in "$HERE/in.liggghts_bed" \
    -var data "$WORK/bed_$N.data" -var lx "$LX" -var ly "$LY" -var steps "$STEPS" -var skin "$SKIN" \
    -var gn "$GN" -var gt "$GT" -echo none -screen none -log "$LOG"
  RATE=$(awk '/^Loop time of/ {print $9 * $12 / $4}' "$LOG")
  echo "RESULT liggghts n=$N ranks=$NP steps=$STEPS particle_steps_per_s=$RATE"
  best_lig=$(awk -v a="$best_lig" -v b="$RATE" 'BEGIN {print (b > a ? b : a)}')
done

best_furrow=$(awk '/^RESULT n=.* bonded=0/ {for (i = 1; i <= NF; ++i) if ($i ~ /^particle_steps_per_s=/) {split($i, r, "="); if (r[2] > m) m = r[2]}} END {print m}' "$WORK/furrow_$N.txt")
best_bonded=$(awk '/^RESULT n=.* bonded=1/ {for (i = 1; i <= NF; ++i) if ($i ~ /^particle_steps_per_s=/) {split($i, r, "="); if (r[2] > m) m = r[2]}} END {print m}' "$WORK/furrow_$N.txt")
echo "== summary (particle-steps per second, best over 1 and 2 threads/ranks)"
echo "furrow unbonded : $best_furrow"
echo "furrow bonded   : $best_bonded"
echo "LIGGGHTS        : $best_lig"
awk -v f="$best_furrow" -v b="$best_bonded" -v l="$best_lig" \
  'BEGIN {printf "ratio furrow/LIGGGHTS = %.2f (unbonded), %.2f (bonded furrow vs unbonded LIGGGHTS)\n", f / l, b / l}'
