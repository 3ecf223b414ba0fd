#!/usr/bin/env bash
# package_check.sh DEB_DIR VERSION SOURCE_DIR: the .deb that Install.BuildDeb made, checked as a
# Debian admin would: lintian (no error), the conffiles, the maintainer scripts run into a root
# of our own (DPKG_ROOT: systemd-sysusers makes the furrow user and group there; systemctl and
# deb-systemd-* are stand-ins that record their calls), the unit (systemd-analyze verify), the
# docs, and then the unit's own command line with the shipped /etc/default/furrow and
# serve.json, paths moved into the root, answering /api/status. As root, the daemon runs as
# one uid and a second uid in its group reads the database, while it runs and after it stopped.
# Last, the README's "Installing" commands name what the package ships. Fails on the first
# thing that is not so.
set -euo pipefail
DEB_DIR=$1
VERSION=$2
SRC=$3
WORK=$(mktemp -d /tmp/furrow-package.XXXXXX)
DAEMON=
cleanup() {
  if [ -n "$DAEMON" ]; then kill "$DAEMON" 2> /dev/null || true; fi
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "== $*"; }
DEB=$(ls "$DEB_DIR"/furrow_"$VERSION"_*.deb)
ROOT=$WORK/root
chmod 0755 "$WORK"  # the second uid below walks into it

step "lintian"
command -v lintian > /dev/null || fail "lintian is not installed (scripts/setup.sh installs it)"
lintian --tag-display-limit 0 "$DEB" > "$WORK/lintian.txt" 2>&1 || true
grep -v 'running with root privileges' "$WORK/lintian.txt" || true
if grep -q '^E: ' "$WORK/lintian.txt"; then fail "lintian reports errors"; fi

step "unpack into $ROOT"
dpkg-deb -x "$DEB" "$ROOT"
dpkg-deb -e "$DEB" "$ROOT/DEBIAN"
printf '/etc/default/furrow\n/etc/furrow/serve.json\n' > "$WORK/want-conffiles"
diff <(sort "$ROOT/DEBIAN/conffiles") "$WORK/want-conffiles" || fail "conffiles"
# Every file in /etc is a conffile (else an upgrade overwrites the admin's edits).
diff <(cd "$ROOT" && find etc -type f | sed 's|^|/|' | sort) "$WORK/want-conffiles" || fail "files in /etc that are not conffiles"
for s in postinst prerm postrm; do
  [ -x "$ROOT/DEBIAN/$s" ] || fail "no $s"
  sh -n "$ROOT/DEBIAN/$s" || fail "$s: syntax"
done
file "$ROOT/usr/bin/furrow" | grep -q ', stripped' || fail "binary not stripped: $(file "$ROOT/usr/bin/furrow")"
gzip -t "$ROOT/usr/share/man/man1/furrow.1.gz" || fail "man page"
head -1 "$ROOT/usr/share/doc/furrow/copyright" | grep -q '^Format: https://www.debian.org/doc/packaging-manuals/copyright-format/1.0/' ||
  fail "copyright is not DEP-5"
zcat "$ROOT/usr/share/doc/furrow/changelog.gz" | head -1 | grep -q "^furrow ($VERSION) " ||
  fail "changelog's last entry is not $VERSION: $(zcat "$ROOT/usr/share/doc/furrow/changelog.gz" | head -1)"
dpkg-deb -f "$DEB" Maintainer | grep -Eq '^[^<]+ <[^@ ]+@[^@ ]+\.[a-z]+>$' || fail "Maintainer: $(dpkg-deb -f "$DEB" Maintainer)"
[ "$(dpkg-deb -f "$DEB" Description | wc -l)" -ge 5 ] || fail "no extended description"

step "the installed docs link only what is installed"
python3 - "$ROOT/usr/share/doc/furrow" <<'PY'
import os, re, sys
top = sys.argv[1]
bad = []
for dirpath, _, files in os.walk(top):
    for f in files:
        if not f.endswith(".md"): continue
        text = open(os.path.join(dirpath, f), encoding="utf-8").read()
        text = re.sub(r"```.*?```", "", text, flags=re.S)
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target) or target.startswith("#"): continue
            path = target.split("#")[0]
            if not os.path.exists(os.path.normpath(os.path.join(dirpath, path))):
                bad.append("%s: %s" % (os.path.relpath(os.path.join(dirpath, f), top), target))
assert not bad, "links to files not installed:\n  " + "\n  ".join(bad)
print("links checked")
PY

step "maintainer scripts into the root (DPKG_ROOT), with stand-ins for systemctl and deb-systemd-*"
mkdir -p "$WORK/bin"
for tool in deb-systemd-helper deb-systemd-invoke systemctl; do
  printf '#!/bin/sh\necho "%s $*" >> "%s/calls.txt"\nexit 0\n' "$tool" "$WORK" > "$WORK/bin/$tool"
  chmod +x "$WORK/bin/$tool"
done
export PATH="$WORK/bin:$PATH"
DPKG_ROOT=$ROOT "$ROOT/DEBIAN/postinst" configure || fail "postinst configure"
grep -E '^furrow:x:[0-9]+:[0-9]+:furrow field logger:/var/lib/furrow:/usr/sbin/nologin$' "$ROOT/etc/passwd" ||
  fail "no furrow user: $(cat "$ROOT/etc/passwd" 2> /dev/null)"
FURROW_UID=$(awk -F: '$1 == "furrow" {print $3}' "$ROOT/etc/passwd")
[ "$FURROW_UID" -lt 1000 ] || fail "furrow is not a system user (uid $FURROW_UID)"
grep -E '^furrow:x:[0-9]+:$' "$ROOT/etc/group" || fail "no furrow group: $(cat "$ROOT/etc/group")"
grep -E '^dialout:x:[0-9]+:(.*,)?furrow(,.*)?$' "$ROOT/etc/group" || fail "furrow is not in dialout"
grep -qx 'deb-systemd-helper unmask furrow.service' "$WORK/calls.txt" || fail "postinst: no unmask"
grep -qx 'deb-systemd-helper enable furrow.service' "$WORK/calls.txt" || fail "postinst: not enabled"
if grep -q 'deb-systemd-invoke' "$WORK/calls.txt"; then fail "postinst started the unit in a DPKG_ROOT"; fi
: > "$WORK/calls.txt"
DPKG_ROOT=$ROOT "$ROOT/DEBIAN/prerm" remove || fail "prerm remove"
DPKG_ROOT=$ROOT "$ROOT/DEBIAN/postrm" remove || fail "postrm remove"
grep -qx 'deb-systemd-helper mask furrow.service' "$WORK/calls.txt" || fail "postrm remove: not masked"
mkdir -p "$ROOT/var/lib/furrow/journal" && touch "$ROOT/var/lib/furrow/field.db"
DPKG_ROOT=$ROOT "$ROOT/DEBIAN/postrm" purge || fail "postrm purge"
grep -qx 'deb-systemd-helper purge furrow.service' "$WORK/calls.txt" || fail "postrm purge: state kept"
[ ! -e "$ROOT/var/lib/furrow" ] || fail "postrm purge left /var/lib/furrow"
grep -q '^furrow:' "$ROOT/etc/passwd" || fail "purge removed the user (Debian keeps system users)"

step "systemd-analyze verify (ExecStart's binary moved into the root)"
UNIT=$ROOT/usr/lib/systemd/system/furrow.service
mkdir -p "$WORK/unit"
sed "s|/usr/bin/furrow|$ROOT/usr/bin/furrow|" "$UNIT" > "$WORK/unit/furrow.service"
MANPATH=$ROOT/usr/share/man systemd-analyze verify "$WORK/unit/furrow.service" > "$WORK/verify.txt" 2>&1 ||
  { cat "$WORK/verify.txt"; fail "systemd-analyze verify"; }
[ ! -s "$WORK/verify.txt" ] || { cat "$WORK/verify.txt"; fail "systemd-analyze verify warns"; }
unit_value() { sed -n "s/^$1=//p" "$UNIT" | tail -1; }
[ "$(unit_value User)" = furrow ] && [ "$(unit_value Group)" = furrow ] || fail "unit: not User=furrow Group=furrow"
[ -z "$(unit_value DynamicUser)" ] || fail "unit: DynamicUser"
[ "$(unit_value StateDirectory)" = furrow ] && [ "$(unit_value StateDirectoryMode)" = 0750 ] || fail "unit: state directory"
# The API token's credential and the outputs' (the names the daemon and outputs/ read).
for cred in furrow-api-token mqtt-password influx-password influx-token; do
  grep -qx "LoadCredential=$cred" "$UNIT" || fail "unit: no LoadCredential=$cred"
done
grep -q 'furrow-api-token' "$ROOT/usr/share/man/man1/furrow.1.gz" 2> /dev/null || zcat "$ROOT/usr/share/man/man1/furrow.1.gz" | grep -q 'furrow\\-api\\-token' ||
  fail "the man page does not name the credential"

step "the unit's command line with the shipped defaults"
# ExecStart with $FURROW_SERVE_ARGS from the shipped /etc/default/furrow (EnvironmentFile=),
# every path moved into the root, and --port 0 added last (8080 may be taken here; a later
# flag overrides the file's, as in the unit).
EXEC=$(unit_value ExecStart)
grep -q '^FURROW_SERVE_ARGS=' "$ROOT/etc/default/furrow" || fail "/etc/default/furrow sets no FURROW_SERVE_ARGS"
SERVE_ARGS=$(sed -n 's/^FURROW_SERVE_ARGS=//p' "$ROOT/etc/default/furrow" | tail -1)
remap() { sed -e "s|/usr/bin/|$ROOT/usr/bin/|g" -e "s|/etc/furrow/|$ROOT/etc/furrow/|g" -e "s|/var/lib/furrow|$ROOT/var/lib/furrow|g"; }
CMDLINE=$(printf '%s\n' "${EXEC//\$FURROW_SERVE_ARGS/$SERVE_ARGS}" | remap)
remap < "$ROOT/etc/furrow/serve.json" > "$WORK/serve.json" && cp "$WORK/serve.json" "$ROOT/etc/furrow/serve.json"
python3 -c 'import json,sys; h=json.load(open(sys.argv[1]))["http"]; assert h["address"] == "127.0.0.1", h' "$ROOT/etc/furrow/serve.json" ||
  fail "the shipped serve.json does not bind loopback"
STATE=$ROOT/var/lib/furrow
mkdir -p -m "$(unit_value StateDirectoryMode)" "$STATE"
BED_CACHE=$(unit_value Environment | sed -n 's/^FURROW_BED_CACHE=//p' | remap)
AS_DAEMON=() AS_READER=() AS_STRANGER=()
if [ "$(id -u)" = 0 ] && command -v setpriv > /dev/null; then
  # The service's user and a member of its group, by number (no accounts made on this machine).
  chown 64000:64000 "$STATE"
  AS_DAEMON=(setpriv --reuid=64000 --regid=64000 --clear-groups)
  AS_READER=(setpriv --reuid=64001 --regid=64001 --groups=64000)
  AS_STRANGER=(setpriv --reuid=64002 --regid=64002 --clear-groups)
fi
: > "$WORK/serve.out"
: > "$WORK/serve.err"
# shellcheck disable=SC2086  # word splitting, as systemd splits $FURROW_SERVE_ARGS
(cd "$STATE" && umask "$(unit_value UMask)" && exec env FURROW_BED_CACHE="$BED_CACHE" ${AS_DAEMON[@]+"${AS_DAEMON[@]}"} \
   $CMDLINE --port 0 > "$WORK/serve.out" 2> "$WORK/serve.err") &
DAEMON=$!
URL=
for _ in $(seq 100); do
  URL=$(sed -n 's|.*listening on \(http://[0-9.:]*\).*|\1|p' "$WORK/serve.out" | head -1)
  [ -n "$URL" ] && break
  kill -0 "$DAEMON" 2> /dev/null || { cat "$WORK/serve.err"; fail "the daemon exited"; }
  sleep 0.1
done
[ -n "$URL" ] || { cat "$WORK/serve.err"; fail "the daemon did not listen"; }
echo "daemon: $CMDLINE --port 0 -> $URL"
case "$URL" in http://127.0.0.1:*) ;; *) fail "not on loopback: $URL" ;; esac
python3 - "$URL" <<'PY'
import json, sys, urllib.request
with urllib.request.urlopen(sys.argv[1] + "/api/status", timeout=10) as r:
    assert r.status == 200, r.status
    st = json.load(r)
assert "link" in st and "open_run" in st, sorted(st)
print("/api/status answers: keys", ", ".join(sorted(st)[:6]), "...")
PY
DB=$STATE/field.db
[ -f "$DB" ] || fail "no database at the shipped config's $DB"
[ -d "$STATE/journal" ] || fail "no journal folder at the shipped config's place"
[ "$(stat -c %a "$DB")" = 640 ] || fail "database mode $(stat -c %a "$DB"), not 640 (UMask=0027)"

step "the database's group reads it"
read_runs() { "$@" "$ROOT/usr/bin/furrow" runs --db "$DB" --json > "$WORK/runs.json" 2> "$WORK/runs.err"; }
stop_daemon() {
  kill -TERM "$DAEMON"
  wait "$DAEMON" || true
  DAEMON=
  # SQLite gives -wal and -shm the database's mode; a reader who may not create them in the
  # folder needs them kept.
  [ -e "$DB-wal" ] && [ -e "$DB-shm" ] || fail "the stopped daemon removed -wal/-shm: readers in the group could not open it"
}
if [ ${#AS_READER[@]} -gt 0 ]; then
  read_runs "${AS_READER[@]}" || { cat "$WORK/runs.err"; fail "a member of the group cannot read the running service's database"; }
  if read_runs "${AS_STRANGER[@]}"; then fail "a user outside the group read the database"; fi
  stop_daemon
  read_runs "${AS_READER[@]}" || { cat "$WORK/runs.err"; fail "a member of the group cannot read the stopped service's database"; }
  echo "read by uid 64001 in group 64000, while the daemon (uid 64000) ran and after it stopped"
else
  stop_daemon
  echo "SKIP: switching uids needs root (setpriv): the modes and the kept -wal/-shm are checked, not a second uid's read"
fi

step "README's Installing section"
python3 - "$SRC/README.md" "$ROOT" "$DEB" "$UNIT" <<'PY'
import os, re, sys
readme, root, deb, unit = sys.argv[1:]
text = open(readme, encoding="utf-8").read()
section = text.split("### Installing", 1)[1]
section = re.split(r"\n##+ ", section, maxsplit=1)[0]
blocks = re.findall(r"```sh\n(.*?)```", section, flags=re.S)
assert blocks, "no ```sh block in the Installing section"
commands = [l.split("#")[0].strip() for b in blocks for l in b.splitlines() if l.split("#")[0].strip()]
unit_text = open(unit).read()
first = commands[0]
assert first.startswith("sudo apt install ./"), first
assert os.path.basename(first.split()[-1]) == os.path.basename(deb), (first, os.path.basename(deb))
made_by_the_service = ("/var/lib/furrow/",)  # StateDirectory=furrow; the paths in it come from the shipped config
assert "StateDirectory=furrow" in unit_text
shipped_config = open(os.path.join(root, "etc/furrow/serve.json")).read()
for c in commands:
    for path in re.findall(r"(?<![\w.])(/(?:etc|usr|var)/[\w./-]+)", c):
        if path.startswith(made_by_the_service):
            assert path.replace("/var/lib/furrow", os.path.join(root, "var/lib/furrow")) in shipped_config or path == "/var/lib/furrow/", \
                "%s: not where the shipped config puts it" % path
        else:
            assert os.path.exists(os.path.join(root, path.lstrip("/"))), "%s: named by `%s`, not in the package" % (path, c)
    if c.startswith("sudo systemctl") or c.startswith("journalctl"):
        assert c.split()[-1] == "furrow" or "-u furrow" in c, c
    if c.startswith("sudo adduser"):
        group = c.split()[-1]
        assert re.search(r"^u %s " % group, open(os.path.join(root, "usr/lib/sysusers.d/furrow.conf")).read(), re.M), c
order = [next(i for i, c in enumerate(commands) if c.startswith(p)) for p in ("sudo apt install", "sudoedit /etc/furrow/serve.json", "sudo systemctl restart furrow", "furrow runs")]
assert order == sorted(order), "the commands are not in the order a user runs them: %s" % commands
print("%d commands checked" % len(commands))
PY
echo "OK"
