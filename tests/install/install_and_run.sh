#!/usr/bin/env bash
# install_and_run.sh BUILD_DIR VERSION DEB_DIR: installs the build into a DESTDIR and takes the
# .deb that Install.BuildDeb made in DEB_DIR, then runs each copy from an empty folder without
# FURROW_PRESET_DIR: `--version`, the
# bundled presets found beside the binary, and one `sim --preset test` pass (the bed from
# $FURROW_BED_CACHE, which the test fixture filled). Fails on the first thing that is not so.
set -euo pipefail
BUILD=$1
VERSION=$2
DEB_DIR=$3
WORK=$(mktemp -d /tmp/furrow-install.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
unset FURROW_PRESET_DIR
fail() { echo "FAIL: $*" >&2; exit 1; }

check_copy() {  # check_copy ROOT: the tree holding usr/bin/furrow
  local root=$1 exe=$1/usr/bin/furrow run
  [ -x "$exe" ] || fail "$exe missing"
  for f in usr/share/furrow/presets/test.json usr/share/furrow/presets/quick.json usr/share/furrow/presets/quick-long.json \
           usr/share/furrow/presets/paper.json \
           usr/share/furrow/scenes/two_spheres_impact.json usr/share/man/man1/furrow.1.gz usr/share/doc/furrow/README.md \
           usr/share/doc/furrow/docs/wire-format.md usr/lib/systemd/system/furrow.service; do
    [ -f "$root/$f" ] || fail "$root/$f missing"
  done
  run=$(mktemp -d "$WORK/run.XXXXXX")
  cd "$run"
  "$exe" --version | tee version.txt
  grep -Eq "^furrow $VERSION \(commit [0-9a-f]{12}(-modified)?\)$" version.txt || fail "--version: $(cat version.txt)"
  # An unknown preset names the folder it looked in: the installed one, not the source tree's.
  if "$exe" sim --preset nosuch --depth-mm 150 --no-progress 2> err.txt; then fail "unknown preset accepted"; fi
  grep -q "not found in $root/usr/share/furrow/presets " err.txt || fail "presets looked up elsewhere: $(cat err.txt)"
  "$exe" sim --preset test --depth-mm 150 --threads 1 --no-progress --json --out pass.h5 > pass.json
  python3 - pass.json <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert s["preset"] == "test", s["preset"]
assert s["samples"] > 100 and s["steady_mean_n"] > 0, (s["samples"], s["steady_mean_n"])
print("pass: %d samples, steady draft %.0f N" % (s["samples"], s["steady_mean_n"]))
PY
  [ -s pass.h5 ] || fail "no result file"
  cd "$WORK"
}

echo "== cmake --install into a DESTDIR"
DESTDIR="$WORK/destdir" cmake --install "$BUILD" --prefix /usr > "$WORK/install.log"
check_copy "$WORK/destdir"

echo "== the .deb (cpack -G DEB, Install.BuildDeb)"
DEB=$(ls "$DEB_DIR"/furrow_"$VERSION"_*.deb)
dpkg-deb -I "$DEB" | tee "$WORK/deb-info.txt" | sed -n '/Package:/,$p'
grep -q "Version: $VERSION" "$WORK/deb-info.txt" || fail "deb version"
# dpkg-shlibdeps put the libraries it links into Depends (a clean machine gets them with apt).
for lib in libhdf5 libsqlite3 libgomp libsystemd0; do
  grep -i "Depends:.*$lib" "$WORK/deb-info.txt" > /dev/null || fail "Depends has no $lib"
done
dpkg-deb -x "$DEB" "$WORK/debroot"
check_copy "$WORK/debroot"
echo "OK"
