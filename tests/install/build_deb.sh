#!/usr/bin/env bash
# build_deb.sh BUILD_DIR OUT_DIR: `cpack -G DEB` once into OUT_DIR, for the install tests that
# share the package (the fixture furrow_deb).
set -euo pipefail
BUILD=$1
OUT=$2
rm -rf "$OUT"
mkdir -p "$OUT"
(cd "$BUILD" && cpack -G DEB -B "$OUT" > "$OUT/cpack.log" 2>&1) || { cat "$OUT/cpack.log"; echo "FAIL: cpack" >&2; exit 1; }
ls "$OUT"/furrow_*.deb
