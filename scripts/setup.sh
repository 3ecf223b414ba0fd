#!/usr/bin/env bash
# Installs what furrow needs to build and test on Debian 12. Idempotent: packages already
# present are not touched, and apt-get runs only when something is missing.
set -euo pipefail

packages=(
  g++ cmake ninja-build pkg-config git
  libboost-dev libsqlite3-dev sqlite3 nlohmann-json3-dev libhdf5-dev
  libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev libomp-dev  # libFuzzer targets (OpenMP for clang: the engine)
  socat procps                    # serial (pty) and process tests
  lintian                         # the .deb checked as Debian checks packages (Install.DebPassesLintian...)
  dpkg-dev file                   # the .deb (cpack: dpkg-shlibdeps finds its Depends)
  libsystemd-dev python3          # sd_notify for the service; python3 for the scripts and demo
  libmosquitto-dev mosquitto openssl  # the MQTT output, the broker its tests run (mosquitto_passwd) and the TLS test's certificates
  influxdb                        # InfluxDB 1.6, the real server the influxdb output is tested against
  slurmctld slurmd slurm-client munge  # the Slurm executor's test starts a one-node cluster of its own
)
# Extra groups, asked for by name: `setup.sh browser`, `setup.sh liggghts`.
for extra in "$@"; do
  case "$extra" in
    browser) packages+=(chromium fonts-dejavu-core) ;;
    liggghts) packages+=(liggghts) ;;
    *) echo "setup.sh: unknown group '$extra' (known: browser, liggghts)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
