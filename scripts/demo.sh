#!/usr/bin/env bash
# The main job (README): installs what is missing, builds, simulates the study's field runs
# (180, 220 and 260 mm, two repeats each, with radio faults), replays them into a fresh
# database and prints the runs.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${JOBS:-$(nproc)}"
bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$JOBS" --target furrow
F=build/release/app/furrow
out=demo
rm -rf "$out" && mkdir -p "$out"
db="$out/furrow.db"
seed=1
for depth in 180 220 260; do
  for repeat in 1 2; do
    rec="$out/run-${depth}mm-r${repeat}.bin"
    "$F" collector-sim --depth-mm "$depth" --duration-s 28 --seed "$seed" \
      --noise-bursts 20 --crc-errors 8 --drop 5 --duplicate 3 --out "$rec"
    id=$("$F" replay "$rec" --db "$db" --depth-mm "$depth" --speed-mps 1 --repeat "$repeat" \
      --moisture-pct 19 --porosity 0.40 --texture "wheat stubble")
    echo "stored run $id from $rec"
    seed=$((seed + 1))
  done
done
echo
"$F" runs --db "$db"
echo
echo "simulations queued by the runs (one per depth; the worker that runs them is the next issue):"
"$F" jobs --db "$db"
echo
echo "database: $db   (furrow runs --db $db --json | furrow export ID --db $db --format h5 --out run.h5)"
