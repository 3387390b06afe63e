#!/usr/bin/env bash
# Installs what moeps needs on Debian 12 (idempotent: already-installed packages are skipped).
# Run as root (or with sudo available). `setup.sh ci` adds what the CI configurations need (scripts/test.sh):
# clang 14 with its sanitizer / libFuzzer runtimes, clang-format, clang-tidy, Doxygen and ccache.
set -euo pipefail
packages=(build-essential cmake pkg-config
          libeigen3-dev libnlopt-cxx-dev coinor-libipopt-dev libsuitesparse-dev libceres-dev
          libboost-test-dev libmujoco-dev libqhull-dev gnuplot-nox
          libopenmpi-dev openmpi-bin nlohmann-json3-dev libcli11-dev
          libegl-dev libopengl-dev libegl-mesa0 libgl1-mesa-dri zlib1g-dev)
if [ "${1:-}" = "ci" ]; then
  packages+=(clang-14 libclang-rt-14-dev clang-format-14 clang-tidy-14 doxygen ccache)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "setup: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
