#!/usr/bin/env bash
# Screenshots of the report's study summary, depth page and live page, made by Debian's chromium,
# headless, into docs/ (docs/screenshot-summary.png, docs/screenshot-depth-DEPTH.png,
# docs/screenshot-live.png: a run opened on the copy and fed for a few seconds by the collector
# simulator over loopback TCP, which needs socat). The pages are served
# by a furrow daemon of this build on a copy of the database, so the database given (by default
# the demo's, demo/furrow.db after `bash scripts/demo.sh`) and any daemon on it are left alone.
#   bash scripts/screenshots.sh [DB [DEPTH_MM]]
set -euo pipefail
cd "$(dirname "$0")/.."
db="${1:-demo/furrow.db}"
depth="${2:-220}"
F="$PWD/build/release/app/furrow"
[ -f "$db" ] || { echo "screenshots: no database $db (run bash scripts/demo.sh first)" >&2; exit 1; }
[ -x "$F" ] || { echo "screenshots: build furrow first (cmake --build --preset release --target furrow)" >&2; exit 1; }
chromium=$(command -v chromium || command -v chromium-browser || true)
[ -n "$chromium" ] || { echo "screenshots: no chromium (bash scripts/setup.sh browser)" >&2; exit 1; }
tmp=$(mktemp -d)
pid=
feeder=
cleanup() {
  [ -n "$feeder" ] && kill "$feeder" 2>/dev/null
  [ -n "$pid" ] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
sqlite3 "$db" ".backup '$tmp/furrow.db'"  # a consistent copy, even while the demo's daemon writes
# The daemon listens for the collector of the live page's run, and serves on a port the system picks.
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
collector_port=$(free_port)
"$F" serve --source "tcp-listen://127.0.0.1:$collector_port" --db "$tmp/furrow.db" --journal-dir "$tmp/journal" \
  --port 0 --no-worker >"$tmp/serve.log" 2>&1 &
pid=$!
url=
for _ in $(seq 100); do
  url=$(grep -so 'http://127\.0\.0\.1:[0-9]*' "$tmp/serve.log" | head -1 || true)
  [ -n "$url" ] && curl -sf "$url/api/status" >/dev/null && break
  url=
  sleep 0.1
done
[ -n "$url" ] || { cat "$tmp/serve.log" >&2; echo "screenshots: the daemon did not start" >&2; exit 1; }
# Sizes that hold the table and the chart; grey text smoothing and 16 levels a channel
# (scripts/png_posterize.py) keep each PNG under 200 KB.
shot() {  # shot PAGE FILE WIDTH,HEIGHT [CHROMIUM OPTION]
  "$chromium" ${4:-} --headless=new --no-sandbox --disable-gpu --hide-scrollbars --no-first-run --disable-extensions \
    --disable-background-networking --disable-lcd-text --user-data-dir="$tmp/profile" --window-size="$3" \
    --screenshot="$PWD/docs/$2" "$url$1" >"$tmp/chromium.log" 2>&1 || { cat "$tmp/chromium.log" >&2; exit 1; }
  python3 scripts/png_posterize.py "docs/$2"
  echo "docs/$2: $1 ($(stat -c %s "docs/$2") bytes)"
}
shot / screenshot-summary.png 1100,1500
shot "/report/depth/$depth" "screenshot-depth-$depth.png" 1100,1150

# The live page: a run on the copy, 8 s of the collector simulator at the depth, then the page,
# given 4 s to read the run's samples, join the stream and draw them.
if command -v socat >/dev/null; then
  curl -sf -X POST "$url/api/runs" -H 'Content-Type: application/json' \
    -d "{\"depth_setpoint_mm\": $depth, \"speed_setpoint_mps\": 1, \"tare_window_s\": 0.5, \"name\": \"$depth mm, screenshot\"}" >/dev/null
  "$F" collector-sim --depth-mm "$depth" --duration-s 60 --tare-s 0.5 --entry-s 0.5 --realtime 2>/dev/null |
    socat - "TCP:127.0.0.1:$collector_port,retry=50,interval=0.1" &
  feeder=$!
  sleep 8
  shot /report/live screenshot-live.png 1100,1150 --timeout=4000
else
  echo "screenshots: no socat, so no docs/screenshot-live.png (apt-get install socat)" >&2
fi
