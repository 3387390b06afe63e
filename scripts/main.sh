#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: set up, build, run the demo (results and pictures in out/demo).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/moeps demo --out out/demo "$@"
